#pragma once
// The files a model was built from (scenario, model file, the files it extends, meshes), so
// that a run can record them and `resume` can refuse to continue a run whose inputs changed.
// The readers call recordInputFile(); compile() collects the names within an InputFileScope.

#include <string>
#include <vector>

namespace fetalsim::scenarios {

/// Note that `path` was read (no effect outside an InputFileScope).
void recordInputFile(const std::string& path);

/// Collects the files recorded while it exists (on this thread), in order, without repeats.
class InputFileScope {
 public:
  InputFileScope();
  ~InputFileScope();
  InputFileScope(const InputFileScope&) = delete;
  InputFileScope& operator=(const InputFileScope&) = delete;
  const std::vector<std::string>& files() const { return files_; }

 private:
  std::vector<std::string> files_;
  InputFileScope* outer_;
};

}  // namespace fetalsim::scenarios
