#pragma once
// Text files that may be gzip-compressed (zlib): run folders kept as validation data store their
// long event logs as events.csv.gz and breakages.csv.gz beside the plain CSV files; readers take
// either. A file is read as gzip when its name ends in ".gz".
#include <string>

namespace agglo::model {

// The whole text of FILE (decompressed if it ends in ".gz"). Throws std::invalid_argument naming
// the file if it cannot be opened or is not valid gzip.
std::string read_text_file(const std::string& file);

// Writes TEXT gzip-compressed (level 9) to FILE.tmp, then renames it to FILE: complete or absent.
// Throws std::runtime_error naming the file on any write error.
void write_gzip_file(const std::string& file, const std::string& text);

// FILE if it exists as a regular file, else FILE.gz if that does, else "".
std::string plain_or_gzip(const std::string& file);

}  // namespace agglo::model
