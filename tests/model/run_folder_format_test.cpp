// The run-folder format (model/run_folder_format.hpp) against its reference page docs/run-folder.md:
// every table's header line is documented there verbatim, so that a column added to the format
// without its documentation fails here; column names are unique within a table.
#include "model/run_folder_format.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace agglo::model::run_folder_format {
namespace {

std::string reference_page() {
  std::ifstream in(std::string(AGGLO_SOURCE_DIR) + "/docs/run-folder.md");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class Table>
void expect_documented(const std::string& page) {
  std::string header = csv_header<Table>();
  header.pop_back();  // the newline
  EXPECT_NE(page.find("## " + std::string(Table::file)), std::string::npos) << Table::file << " has no section";
  EXPECT_NE(page.find("`" + header + "`"), std::string::npos) << Table::file << ": header " << header << " not documented";
  for (const auto& name : Table::names)
    EXPECT_NE(page.find("| `" + std::string(name) + "` |"), std::string::npos)
        << Table::file << ": column " << name << " has no row in the table of columns";
  EXPECT_EQ(std::set<std::string_view>(Table::names.begin(), Table::names.end()).size(), Table::names.size())
      << Table::file << " repeats a column";
  EXPECT_LE(Table::required, Table::names.size());
}

TEST(RunFolderFormat, EveryTableIsDocumented) {
  const std::string page = reference_page();
  ASSERT_FALSE(page.empty()) << "docs/run-folder.md not found";
  expect_documented<EventsCsv>(page);
  expect_documented<BreakagesCsv>(page);
  expect_documented<CountsCsv>(page);
  expect_documented<PdfCollisionCsv>(page);
  expect_documented<PdfBreakageCsv>(page);
  expect_documented<AgglomeratesCsv>(page);
  expect_documented<BreakageBySizeCsv>(page);
  expect_documented<FlowStatsCsv>(page);
  EXPECT_NE(page.find("## " + std::string(run_json)), std::string::npos);
}

TEST(RunFolderFormat, HeaderLineJoinsTheColumnsInOrder) {
  EXPECT_EQ(csv_header<AgglomeratesCsv>(), "t,A,N\n");
  EXPECT_EQ(AgglomeratesCsv::names[AgglomeratesCsv::n], "N");
  EXPECT_EQ(EventsCsv::names[EventsCsv::q], "Q");
  EXPECT_EQ(BreakagesCsv::names[BreakagesCsv::mechanism], "mechanism");
  EXPECT_EQ(FlowStatsCsv::names[FlowStatsCsv::kmax_eta], "kmax_eta");
}

}  // namespace
}  // namespace agglo::model::run_folder_format
