// The one error type of the dataset readers: which file, which line, what is wrong.
#pragma once

#include <stdexcept>
#include <string>

namespace coopnav::datasets {

/// A file of a dataset is wrong. what() reads "<file>:<line>: <detail>" (line 0: the file as a whole,
/// e.g. it cannot be opened). `file` is the path as opened.
class DatasetError : public std::runtime_error {
public:
  DatasetError(std::string file, int line, const std::string& detail)
      : std::runtime_error(file + ":" + std::to_string(line) + ": " + detail),
        file_(std::move(file)),
        line_(line),
        detail_(detail) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& detail() const { return detail_; }

private:
  std::string file_;
  int line_;
  std::string detail_;
};

}  // namespace coopnav::datasets
