// File: cli/output.h
//
// How commands print: readable tables for people, JSON (nlohmann) for programs, to standard output
// or to a file given by -o/--out. A file is written to a temporary name and renamed, so a failed
// run never leaves half a file.
#ifndef MOCAPDB_CLI_OUTPUT_H_
#define MOCAPDB_CLI_OUTPUT_H_

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::cli {

// A text table with a header row; columns are padded to their widest cell. Cells listed in
// `right_aligned` (column indices) are right-aligned (numbers).
class Table {
 public:
  explicit Table(std::vector<std::string> header, std::vector<int> right_aligned = {});
  void AddRow(std::vector<std::string> cells);
  std::string Render() const;
  bool empty() const { return rows_.empty(); }

 private:
  std::vector<std::string> header_;
  std::vector<int> right_aligned_;
  std::vector<std::vector<std::string>> rows_;
};

// Writes `text` to `out_path`, or to standard output when it is empty or "-".
// IOError naming the path when the file cannot be written.
Status WriteOutput(std::string_view text, const std::string& out_path);

// JSON text (2-space indent, trailing newline) written as WriteOutput does.
Status WriteJson(const nlohmann::json& value, const std::string& out_path);

// "0.123", "12.5": a number with at most `digits` decimals and no trailing zeros.
std::string FormatNumber(double value, int digits = 3);

// "content=walk style=sad".
std::string FormatLabels(const Labels& labels);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_OUTPUT_H_
