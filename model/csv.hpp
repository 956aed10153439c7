#pragma once
// Number fields of the text files agglo reads (CSV tables such as `agglo predict --initial` and
// `--impact-pdf-file`, option values such as `--pdf-window T0:T1`): a decimal number with optional
// sign, fraction and exponent, surrounded by optional blanks, and nothing else — std::stod would take
// "0.2x" as 0.2 and "0x1" as 1.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace agglo::model {

// The number in `field`, or std::nullopt if it is empty, not wholly a decimal number (trailing
// characters, hex, a second sign) or not finite (inf, nan, out of the double range).
std::optional<double> parse_number(std::string_view field);

// Removes a UTF-8 byte-order mark (EF BB BF, as spreadsheet programs write it) from the start of a
// file's first line.
void strip_byte_order_mark(std::string& first_line);

// The comma-separated cells of one CSV line, each without surrounding blanks (and without a
// trailing carriage return); a trailing comma gives a last empty cell.
std::vector<std::string> split_csv_line(std::string_view line);

}  // namespace agglo::model
