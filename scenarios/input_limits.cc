#include "scenarios/input_limits.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "scenarios/scenario.h"

namespace fetalsim::scenarios {

std::string excerpt(std::string_view text) {
  std::size_t cut = text.size();
  if (cut > kMaxEchoBytes) {
    cut = kMaxEchoBytes;
    // Not inside a UTF-8 sequence: back up over continuation bytes (10xxxxxx).
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  }
  std::string out;
  out.reserve(cut + 32);
  for (std::size_t i = 0; i < cut; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c < 0x20 || c == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (cut < text.size()) out += "… (" + std::to_string(text.size()) + " bytes in all)";
  return out;
}

std::string readInputFile(const std::string& path, std::size_t max_bytes, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(excerpt(path) + ": is a directory, not a " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(excerpt(path) + ": cannot open the " + what);
  // Read at most max_bytes + 1 (the size of a pipe or a device is not known in advance).
  std::string text;
  std::vector<char> buf(std::size_t(1) << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::size_t got = static_cast<std::size_t>(in.gcount());
    if (text.size() + got > max_bytes)
      throw InputError(excerpt(path) + ": the " + what + " is larger than the limit of " + std::to_string(max_bytes) +
                       " bytes");
    text.append(buf.data(), got);
  }
  if (in.bad()) throw InputError(excerpt(path) + ": cannot read the " + what);
  return text;
}

void checkTomlNesting(std::string_view s, const std::string& origin) {
  // Depths: a key a.b.c under the table [t.u] sits at depth 2 + 3; an array or inline table
  // that is the value of a key has that key's depth, and each element one more. The scan
  // follows TOML's grammar only as far as it needs to (strings, comments, '=', ',', brackets);
  // malformed text is left to the parser, but every bracket and every dot of a key counts,
  // so the depth it computes is never below what the parser will nest.
  struct Open {
    char kind;  // '[' or '{'
    int depth;  // of the array or table itself
  };
  std::vector<Open> stack;
  int table_depth = 0;  // of the current [table] (its header's dotted parts)
  int key_dots = 0;     // dots of the key being read
  int value_depth = 0;  // of the value after the last '='
  bool in_value = false, in_header = false;
  std::size_t line = 1;
  const std::size_t n = s.size();
  auto check = [&](int depth) {
    if (depth > kMaxTomlNesting)
      throw InputError(excerpt(origin) + ":" + std::to_string(line) + ": nested deeper than " +
                       std::to_string(kMaxTomlNesting) + " levels (dotted keys, tables, arrays and inline tables together)");
  };
  auto keyBase = [&]() { return stack.empty() ? table_depth : stack.back().depth; };
  // The depth an array or inline table opened here would have.
  auto openDepth = [&]() {
    if (!stack.empty() && stack.back().kind == '[') return stack.back().depth + 1;
    return in_value ? value_depth : keyBase() + key_dots + 1;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const char c = s[i];
    switch (c) {
      case '\n':
        ++line;
        if (stack.empty()) {  // the next key (arrays may span lines; inline tables may not)
          in_value = in_header = false;
          key_dots = 0;
        }
        break;
      case '#':
        while (i + 1 < n && s[i + 1] != '\n') ++i;
        break;
      case '"':
      case '\'': {
        const bool multi = i + 2 < n && s[i + 1] == c && s[i + 2] == c;
        if (multi) {
          i += 3;
          for (; i < n; ++i) {
            if (s[i] == '\n') ++line;
            if (c == '"' && s[i] == '\\') {
              if (i + 1 < n && s[i + 1] == '\n') ++line;
              ++i;
              continue;
            }
            if (s[i] == c && i + 2 < n && s[i + 1] == c && s[i + 2] == c) {
              i += 2;
              while (i + 1 < n && s[i + 1] == c) ++i;  // up to two quotes may end the content
              break;
            }
          }
        } else {
          for (++i; i < n && s[i] != '\n'; ++i) {
            if (c == '"' && s[i] == '\\') {
              if (i + 1 < n && s[i + 1] != '\n') ++i;
              continue;
            }
            if (s[i] == c) break;
          }
          if (i < n && s[i] == '\n') --i;  // unterminated: the newline ends the line as usual
        }
        break;
      }
      case '.':
        if (!in_value) {
          ++key_dots;
          check((in_header ? 0 : keyBase()) + key_dots + 1);
        }
        break;
      case '=':
        if (!in_value && !in_header) {
          value_depth = keyBase() + key_dots + 1;
          check(value_depth);
          key_dots = 0;
          in_value = true;
        }
        break;
      case ',':
        if (!stack.empty() && stack.back().kind == '{') {
          in_value = false;
          key_dots = 0;
        }
        break;
      case '[':
        if (stack.empty() && !in_value && !in_header) {  // a table header, [t] or [[t]]
          in_header = true;
          key_dots = 0;
          if (i + 1 < n && s[i + 1] == '[') ++i;
          check(1);
        } else {
          const int d = openDepth();
          stack.push_back({'[', d});
          check(d);
          in_value = true;
        }
        break;
      case '{': {
        const int d = openDepth();
        stack.push_back({'{', d});
        check(d);
        in_value = false;
        key_dots = 0;
        break;
      }
      case ']':
        if (in_header && stack.empty()) {
          table_depth = key_dots + 1;
          key_dots = 0;
          in_header = false;
          in_value = true;  // nothing but a comment may follow on the line
          if (i + 1 < n && s[i + 1] == ']') ++i;
          break;
        }
        [[fallthrough]];
      case '}':
        if (!stack.empty()) stack.pop_back();
        in_value = true;  // after a value: ',' or the end of the enclosing one
        break;
      default:
        break;
    }
  }
}

}  // namespace fetalsim::scenarios
