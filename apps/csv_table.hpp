#pragma once
/**
 * A CSV table as grainpile writes and reads them: lines starting with '#' are comments (kept,
 * with their line numbers), empty lines are skipped, the first other line is the header row
 * and every later line is one row. Fields are split at every ',' (no quoting of commas); a
 * trailing ',' ends in an empty field. Rows keep the number of fields they have: a reader
 * that needs a fixed width checks it (requireWidth) or reads cells through number(), which
 * names the file and line of a short row.
 *
 * Every message names the file (the name given) and the line: "<name>:<line>: ...".
 */
#include <cstddef>
#include <filesystem>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grainpile::app {

/// Parses a whole field as a decimal number (a leading '+' allowed); nullopt for anything
/// else, including an empty field. "inf" and "nan" parse (check std::isfinite).
std::optional<double> parseCsvNumber(std::string_view text);

/**
 * A field as a finite number.
 * @param where the file and line, "<name>:<line>: "
 * @param column the column's name, for the message
 * @throws ConfigError "<where>column '<column>': '<text>' is not a number" (or "is not a
 *   finite number")
 */
double csvCellNumber(const std::string& text, const std::string& where, const std::string& column);

class CsvTable {
 public:
  struct Options {
    /// Strip blanks around each line and field, and one pair of double quotes around a field;
    /// a line that is blank after stripping is skipped. Off: only a trailing '\r' is removed.
    bool trim = false;
  };
  struct Line {
    std::size_t number = 0;  ///< 1-based line number in the file
    std::vector<std::string> fields;
  };
  struct Comment {
    std::size_t number = 0;
    std::string text;  ///< the whole line, '#' included
  };

  /// Reads path; its name in messages is path as given.
  /// @throws ConfigError "cannot open '<path>'"
  static CsvTable read(const std::filesystem::path& path, const Options& options);
  static CsvTable read(const std::filesystem::path& path) { return read(path, Options{}); }
  /// Reads a stream; name stands for the file in messages.
  /// @throws ConfigError "<name>: read error" when the stream fails
  static CsvTable parse(std::istream& in, const std::string& name, const Options& options);
  static CsvTable parse(std::istream& in, const std::string& name) { return parse(in, name, Options{}); }

  const std::string& name() const { return name_; }
  /// Whether there was a header row (false: the file holds comments and blank lines only).
  bool hasHeader() const { return header_.has_value(); }
  /// The header row. @pre hasHeader()
  const Line& header() const { return *header_; }
  const std::vector<Line>& rows() const { return rows_; }
  std::size_t rowCount() const { return rows_.size(); }
  const std::vector<Comment>& comments() const { return comments_; }

  /// Index of the header field equal to name; nullopt when there is none or no header.
  std::optional<std::size_t> findColumn(std::string_view name) const;
  /// As findColumn. @throws ConfigError "<name>:<line>: no column 'x' (columns: a, b)"
  std::size_t column(std::string_view name) const;

  /// "<name>:<line>: " for a message about the row at index row.
  std::string where(std::size_t row) const;
  /// Field col of row, as text. @throws ConfigError naming file and line for a short row
  const std::string& text(std::size_t row, std::size_t col) const;
  /// Field col of row as a finite number.
  /// @throws ConfigError "<name>:<line>: column '<header>': '<text>' is not a number" (or "is
  ///   not a finite number"), or as text() for a short row
  double number(std::size_t row, std::size_t col) const;
  /// Column name as numbers, one per row (as number()).
  std::vector<double> numbers(std::string_view name) const;

  /// @throws ConfigError "<name>:<line>: a row has N fields, the header M" for the first row
  ///   whose width differs from the header's
  void requireHeaderWidth() const;

 private:
  std::string columnName(std::size_t col) const;

  std::string name_;
  std::optional<Line> header_;
  std::vector<Line> rows_;
  std::vector<Comment> comments_;
};

}  // namespace grainpile::app
