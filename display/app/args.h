// A small command-line option parser: each command declares its options (with help text), so
// `--help` lists them and an unknown option is an error that lists the valid ones.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace tessera::cli {

class Args {
 public:
  // `usage` is the one-line synopsis, `summary` a sentence on what the command does.
  Args(std::string command, std::string usage, std::string summary);

  // Declare an option taking a value (`--name VALUE` or `--name=VALUE`). `repeatable` options may
  // appear several times; all values are kept.
  Args& option(const std::string& name, const std::string& metavar, const std::string& help,
               const std::string& default_value = "", bool repeatable = false);
  // Declare a flag (`--name`, no value).
  Args& flag(const std::string& name, const std::string& help);
  // Declare positional arguments (shown in help only; they are collected in order).
  Args& positional(const std::string& name, const std::string& help);

  // Parses argv[first..]. Returns false if --help was given (help has been printed to stdout).
  // Throws InputError for unknown options, missing values and missing positionals.
  bool parse(int argc, char** argv, int first);

  bool has(const std::string& name) const;         // given on the command line (or flag set)
  bool declared(const std::string& name) const;    // the command has this option
  std::string get(const std::string& name) const;  // value, or the declared default
  std::vector<std::string> getAll(const std::string& name) const;
  double getDouble(const std::string& name) const;
  long long getInt(const std::string& name) const;
  // "WxH" such as 1024x768.
  std::pair<int, int> getSize(const std::string& name) const;
  const std::vector<std::string>& positionals() const { return positionals_; }

  std::string help() const;

 private:
  struct Option {
    std::string metavar, help, default_value;
    bool takes_value = true;
    bool repeatable = false;
  };
  std::string command_, usage_, summary_;
  std::vector<std::string> order_;
  std::map<std::string, Option> options_;
  std::vector<std::pair<std::string, std::string>> positional_help_;
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positionals_;
};

}  // namespace tessera::cli
