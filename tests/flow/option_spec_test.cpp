// Options as data (flow/option_spec.hpp): the stored form, the checks and the restart whitelist
// follow from the rows of a table alone.
#include "flow/option_spec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using namespace agglo::flow;

struct Toy {
  double length = 2.0;
  int count = 3;
  std::string mode = "fast";
  bool enabled = true;
  std::vector<std::string> laws{"a", "b"};
  double optional = std::numeric_limits<double>::quiet_NaN();
  double added_later = 0.5;
};

const OptionTable<Toy>& toy_table() {
  static const OptionTable<Toy> table{
      real_option<Toy>("length", "G", "a length [L0]", &Toy::length, positive()).may_change_on_restart(),
      int_option<Toy>("count", "G", "a count", &Toy::count, at_least(1)).stored_as("n").formerly({"number"}),
      choice_option<Toy>("mode", "G", "fast|slow", &Toy::mode, {"fast", "slow"}),
      on_off_option<Toy>("enabled", "G", "on|off", &Toy::enabled),
      list_option<Toy>("laws", "G", "comma list", &Toy::laws),
      optional_real_option<Toy>("optional", "G", "not given unless given", &Toy::optional, non_negative()),
      real_option<Toy>("added-later", "G", "an option of a later release", &Toy::added_later)
          .stored_before_it_existed(0.25),
  };
  return table;
}

std::string refusal(const Toy& t) {
  try {
    check_options(toy_table(), t);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST(OptionSpec, StoredFormHoldsEveryRowUnderItsStoredKey) {
  Toy t;
  t.optional = 1.5;
  const auto j = stored_json(toy_table(), t);
  EXPECT_EQ(j.size(), 7u);
  EXPECT_EQ(j["length"], 2.0);
  EXPECT_EQ(j["n"], 3);  // stored_as
  EXPECT_FALSE(j.contains("count"));
  EXPECT_EQ(j["enabled"], true);
  EXPECT_EQ(j["laws"], nlohmann::json({"a", "b"}));
  EXPECT_EQ(j["added_later"], 0.5);  // '-' becomes '_'
  EXPECT_EQ(stored_json(toy_table(), Toy{})["optional"], nullptr);  // NaN: not given
}

TEST(OptionSpec, ReadingTheStoredFormRestoresTheStructAndFillsOptionsOfALaterRelease) {
  Toy t;
  t.length = 7.0;
  t.count = 9;
  t.mode = "slow";
  t.enabled = false;
  t.laws = {"c"};
  t.optional = 0.0;
  auto j = stored_json(toy_table(), t);
  const Toy back = from_stored_json(toy_table(), j);
  EXPECT_EQ(back.length, 7.0);
  EXPECT_EQ(back.count, 9);
  EXPECT_EQ(back.mode, "slow");
  EXPECT_FALSE(back.enabled);
  EXPECT_EQ(back.laws, std::vector<std::string>{"c"});
  EXPECT_EQ(back.optional, 0.0);
  j.erase("added_later");  // written before the option existed
  EXPECT_EQ(from_stored_json(toy_table(), j).added_later, 0.25);
  j.erase("n");  // every other key is required
  EXPECT_THROW(from_stored_json(toy_table(), j), nlohmann::json::out_of_range);
}

TEST(OptionSpec, ChecksNameTheOptionItsValueAndWhatIsAllowed) {
  EXPECT_EQ(refusal(Toy{}), "");
  Toy t;
  t.length = -1.0;
  EXPECT_EQ(refusal(t), "--length = -1 is not allowed: must be a finite number > 0");
  t = Toy{};
  t.count = 0;
  EXPECT_EQ(refusal(t), "--count = 0 is not allowed: must be >= 1");
  t = Toy{};
  t.mode = "medium";
  EXPECT_EQ(refusal(t), "--mode = medium is not allowed: must be fast|slow");
  t = Toy{};
  t.optional = -2.0;
  EXPECT_EQ(refusal(t), "--optional = -2 is not allowed: must be a finite number >= 0");
}

TEST(OptionSpec, CommandLineTextIsReadIntoTheMembers) {
  Toy t;
  const auto& rows = toy_table();
  rows[3].set(t, std::string("off"));
  EXPECT_FALSE(t.enabled);
  EXPECT_THROW(rows[3].set(t, std::string("maybe")), std::invalid_argument);
  rows[4].set(t, std::string(" x , y,,z "));
  EXPECT_EQ(t.laws, (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(std::get<std::string>(rows[4].get(t)), "x,y,z");
}

TEST(OptionSpec, TheRestartWhitelistAndTheEarlierSpellingsComeFromTheRows) {
  EXPECT_EQ(restart_options(toy_table()), std::vector<std::string>{"length"});
  EXPECT_EQ(restart_stored_keys(toy_table()), std::vector<std::string>{"length"});
  EXPECT_EQ(toy_table()[1].old_names, std::vector<std::string>{"number"});
}
