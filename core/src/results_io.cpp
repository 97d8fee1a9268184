#include "ctol/results_io.hpp"

#include <cmath>
#include <fstream>
#include <system_error>

#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/errors.hpp"

namespace ctol {
namespace {

void require_finite(const nlohmann::json& node, const std::string& where) {
  if (node.is_number_float() && !std::isfinite(node.get<double>())) {
    throw Error(fmt::format("refusing to write a non-finite number at '{}'", where));
  }
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) require_finite(value, where + "/" + key);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      require_finite(node[i], where + "/" + std::to_string(i));
    }
  }
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  std::error_code error;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), error);
  if (error) {
    throw Error(
        fmt::format("cannot create folder '{}': {}", path.parent_path().string(), error.message()));
  }
  // The process id keeps two programs writing the same target from sharing a temporary.
  const std::filesystem::path temporary =
      path.string() + fmt::format(".tmp{}", static_cast<long>(::getpid()));
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      out.close();
      std::filesystem::remove(temporary, error);
      throw Error(fmt::format("cannot write '{}'", temporary.string()));
    }
  }
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw Error(fmt::format("cannot rename '{}' to '{}'", temporary.string(), path.string()));
  }
}

void write_json(const std::filesystem::path& path, const nlohmann::json& document) {
  require_finite(document, "");
  write_file_atomically(path, document.dump(2) + "\n");
}

CsvTable::CsvTable(std::vector<std::string> columns) : columns_(std::move(columns)) {}

void CsvTable::add_row(const std::vector<double>& row) {
  if (row.size() != columns_.size()) {
    throw Error(fmt::format("CSV row has {} values for {} columns", row.size(), columns_.size()));
  }
  rows_.push_back(row);
}

std::string CsvTable::to_string() const {
  std::string text = fmt::format("{}\n", fmt::join(columns_, ","));
  text.reserve(text.size() + rows_.size() * columns_.size() * 24);
  for (const auto& row : rows_) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      // {} is the shortest text that reads back as the same double.
      if (i > 0) text.push_back(',');
      fmt::format_to(std::back_inserter(text), "{}", row[i]);
    }
    text.push_back('\n');
  }
  return text;
}

void CsvTable::write(const std::filesystem::path& path) const {
  write_file_atomically(path, to_string());
}

nlohmann::json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("cannot open '{}'", path.string()));
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("'{}' is not valid JSON: {}", path.string(), e.what()));
  }
}

}  // namespace ctol
