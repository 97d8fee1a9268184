#include <cmath>
#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/errors.hpp"
#include "ctol/results_io.hpp"

using namespace ctol;

TEST_CASE("results io: atomic writes leave no temporary and refuse NaN", "[results_io]") {
  const std::filesystem::path folder = std::filesystem::temp_directory_path() / "ctol_io_test";
  std::filesystem::remove_all(folder);
  write_json(folder / "a" / "metrics.json", {{"x", 1.5}});
  CHECK(read_json(folder / "a" / "metrics.json")["x"] == 1.5);
  CHECK_THROWS_AS(write_json(folder / "b.json", {{"x", {1.0, NAN}}}), Error);
  CHECK(!std::filesystem::exists(folder / "b.json"));
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder)) {
    if (entry.is_regular_file()) ++files;
  }
  CHECK(files == 1);  // no .tmp left behind
  std::filesystem::remove_all(folder);
}

TEST_CASE("results io: CSV has a header and round-trips doubles exactly", "[results_io]") {
  CsvTable table({"t_s", "value"});
  table.add_row({0.1, 1.0 / 3.0});
  CHECK_THROWS_AS(table.add_row({1.0}), Error);
  const std::string text = table.to_string();
  CHECK(text.rfind("t_s,value\n", 0) == 0);
  const double back = std::stod(text.substr(text.find(',', 10) + 1));
  CHECK(back == 1.0 / 3.0);
}
