#include "display/app/args.h"

#include <charconv>
#include <cstdio>
#include <sstream>

#include "common/base/error.h"

namespace tessera::cli {

Args::Args(std::string command, std::string usage, std::string summary)
    : command_(std::move(command)), usage_(std::move(usage)), summary_(std::move(summary)) {
  flag("help", "print this help and exit");
}

Args& Args::option(const std::string& name, const std::string& metavar, const std::string& help,
                   const std::string& default_value, bool repeatable) {
  order_.push_back(name);
  options_[name] = Option{metavar, help, default_value, true, repeatable};
  return *this;
}

Args& Args::flag(const std::string& name, const std::string& help) {
  order_.push_back(name);
  options_[name] = Option{"", help, "", false, false};
  return *this;
}

Args& Args::positional(const std::string& name, const std::string& help) {
  positional_help_.emplace_back(name, help);
  return *this;
}

bool Args::parse(int argc, char** argv, int first) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.size() > 2 && a.rfind("--", 0) == 0) {
      std::string name = a.substr(2), value;
      bool has_inline = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_inline = true;
      }
      auto it = options_.find(name);
      if (it == options_.end()) {
        std::string valid;
        for (const auto& o : order_) valid += (valid.empty() ? "--" : ", --") + o;
        throw InputError(command_ + ": unknown option '--" + name + "'; valid options: " + valid);
      }
      if (name == "help") {
        std::fputs(help().c_str(), stdout);
        return false;
      }
      if (!it->second.takes_value) {
        if (has_inline) throw InputError(command_ + ": option '--" + name + "' takes no value");
        values_[name].push_back("1");
        continue;
      }
      if (!has_inline) {
        if (i + 1 >= argc)
          throw InputError(command_ + ": option '--" + name + "' needs a value (" + it->second.metavar + ")");
        value = argv[++i];
      }
      auto& v = values_[name];
      if (!v.empty() && !it->second.repeatable)
        throw InputError(command_ + ": option '--" + name + "' given more than once");
      v.push_back(value);
    } else {
      positionals_.push_back(a);
    }
  }
  if (positionals_.size() < positional_help_.size())
    throw InputError(command_ + ": missing argument " + positional_help_[positionals_.size()].first +
                     "\nusage: " + usage_);
  return true;
}

bool Args::declared(const std::string& name) const {
  return options_.count(name) > 0;
}

bool Args::has(const std::string& name) const {
  return values_.count(name) != 0;
}

std::string Args::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end()) return it->second.back();
  auto o = options_.find(name);
  TESSERA_CHECK(o != options_.end());
  return o->second.default_value;
}

std::vector<std::string> Args::getAll(const std::string& name) const {
  auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

double Args::getDouble(const std::string& name) const {
  const std::string s = get(name);
  try {
    size_t used = 0;
    double v = std::stod(s, &used);
    if (used == s.size()) return v;
  } catch (const std::exception&) {
  }
  throw InputError(command_ + ": option '--" + name + "' expects a number, found '" + s + "'");
}

long long Args::getInt(const std::string& name) const {
  const std::string s = get(name);
  long long v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size())
    throw InputError(command_ + ": option '--" + name + "' expects an integer, found '" + s + "'");
  return v;
}

std::pair<int, int> Args::getSize(const std::string& name) const {
  const std::string s = get(name);
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w <= 0 ||
      h <= 0)
    throw InputError(command_ + ": option '--" + name + "' expects WIDTHxHEIGHT such as 1024x768, found '" +
                     s + "'");
  return {w, h};
}

std::string Args::help() const {
  std::ostringstream os;
  os << "usage: " << usage_ << "\n\n" << summary_ << "\n";
  if (!positional_help_.empty()) {
    os << "\narguments:\n";
    for (const auto& [n, h] : positional_help_) os << "  " << n << "\n      " << h << "\n";
  }
  os << "\noptions:\n";
  for (const auto& name : order_) {
    const Option& o = options_.at(name);
    os << "  --" << name;
    if (o.takes_value) os << " " << o.metavar;
    os << "\n      " << o.help;
    if (!o.default_value.empty()) os << " (default: " << o.default_value << ")";
    os << "\n";
  }
  return os.str();
}

}  // namespace tessera::cli
