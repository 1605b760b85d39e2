#include "scenarios/input_files.h"

#include <algorithm>
#include <filesystem>

namespace fetalsim::scenarios {

namespace {
thread_local InputFileScope* g_scope = nullptr;
thread_local std::vector<std::string>* g_files = nullptr;
}  // namespace

void recordInputFile(const std::string& path) {
  if (!g_files) return;
  std::error_code ec;
  std::filesystem::path p = std::filesystem::absolute(path, ec);
  const std::string name = (ec ? std::filesystem::path(path) : p).lexically_normal().string();
  if (std::find(g_files->begin(), g_files->end(), name) == g_files->end()) g_files->push_back(name);
}

InputFileScope::InputFileScope() : outer_(g_scope) {
  g_scope = this;
  g_files = &files_;
}

InputFileScope::~InputFileScope() {
  g_scope = outer_;
  g_files = outer_ ? &outer_->files_ : nullptr;
  if (outer_)
    for (const auto& f : files_) recordInputFile(f);
}

}  // namespace fetalsim::scenarios
