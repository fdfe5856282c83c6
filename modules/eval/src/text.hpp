#pragma once
// Text fields of the files a run and the simulator write (CSV cells, numbers), shared by the
// evaluation readers.
#include <string>
#include <vector>

namespace aeroptam::eval::detail {

/// One CSV line into cells ("..." quoting with "" for a quote, as CsvWriter writes them).
std::vector<std::string> split_csv_line(const std::string& line);
/// The whole cell as a number ("nan" and "inf" included); false when it is not one.
bool to_double(const std::string& s, double& v);

}  // namespace aeroptam::eval::detail
