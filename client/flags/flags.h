// Command-line flags of covplan's programs (the CLI, the robot simulator) without CLI11's
// header: CLI11 2.1 is header-only and compiles its validators into every file that includes
// it (about 8 s a file at -O3), so flags.cc is the only file of these programs that does.
//
//   Program program("covplan: ...");
//   Command plan = program.Subcommand("plan", "plan viewpoints ...");
//   plan.Option("--spacing", spacing_m, "candidate spacing, m").Range(0.05, 10).ShowDefault();
//   if (int code = program.Parse(argc, argv); code >= 0) return code;  // --help, or an error
//   if (plan.parsed()) ...
//
// Option() takes std::string, bool, int, unsigned, long, unsigned long, long long, unsigned long
// long, float, double, and std::vector of std::string, int, unsigned, float and double (flags.cc
// instantiates these). A Command and an Opt refer into their Program, which must outlive them.
// Thread safety: none; used by main() before anything else runs.
#ifndef COVPLAN_CLIENT_FLAGS_FLAGS_H_
#define COVPLAN_CLIENT_FLAGS_FLAGS_H_

#include <memory>
#include <string>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace covplan::flags {

class Opt {
 public:
  explicit Opt(CLI::Option* option) : option_(option) {}
  Opt& Required();
  Opt& ShowDefault();  // the help shows the value it had when declared
  Opt& Range(double min, double max);
  Opt& OneOf(const std::vector<std::string>& values);
  Opt& Delimiter(char delimiter);  // "1,2,3" for a vector option
  bool given() const;              // on the command line (after Parse)

 private:
  CLI::Option* option_;
};

class Command {
 public:
  explicit Command(CLI::App* app) : app_(app) {}
  // A positional argument when `name` has no leading '-'; "--name,-n" gives a short name too.
  template <typename T>
  Opt Option(const std::string& name, T& value, const std::string& help);
  Opt Flag(const std::string& name, bool& value, const std::string& help);
  Command Subcommand(const std::string& name, const std::string& help);
  void RequireSubcommand();  // exactly one of its subcommands
  bool parsed() const;       // this (sub)command was given (after Parse)

 private:
  CLI::App* app_;
};

class Program {
 public:
  explicit Program(const std::string& description);
  ~Program();
  Command root() { return Command(app_.get()); }
  Command Subcommand(const std::string& name, const std::string& help) {
    return root().Subcommand(name, help);
  }
  // Parses argv: -1 to go on, else the exit code to return (0 after --help, non-zero after an
  // error CLI11 printed).
  int Parse(int argc, char** argv);

 private:
  std::unique_ptr<CLI::App> app_;
};

}  // namespace covplan::flags

#endif  // COVPLAN_CLIENT_FLAGS_FLAGS_H_
