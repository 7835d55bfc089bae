#include "client/flags/flags.h"

#include <CLI/CLI.hpp>

namespace covplan::flags {

Opt& Opt::Required() {
  option_->required();
  return *this;
}

Opt& Opt::ShowDefault() {
  option_->capture_default_str();
  return *this;
}

Opt& Opt::Range(double min, double max) {
  option_->check(CLI::Range(min, max));
  return *this;
}

Opt& Opt::OneOf(const std::vector<std::string>& values) {
  option_->check(CLI::IsMember(values));
  return *this;
}

Opt& Opt::Delimiter(char delimiter) {
  option_->delimiter(delimiter);
  return *this;
}

bool Opt::given() const { return option_->count() > 0; }

template <typename T>
Opt Command::Option(const std::string& name, T& value, const std::string& help) {
  return Opt(app_->add_option(name, value, help));
}

Opt Command::Flag(const std::string& name, bool& value, const std::string& help) {
  return Opt(app_->add_flag(name, value, help));
}

Command Command::Subcommand(const std::string& name, const std::string& help) {
  return Command(app_->add_subcommand(name, help));
}

void Command::RequireSubcommand() { app_->require_subcommand(1); }

bool Command::parsed() const { return app_->parsed(); }

Program::Program(const std::string& description) : app_(std::make_unique<CLI::App>(description)) {}

Program::~Program() = default;

int Program::Parse(int argc, char** argv) {
  try {
    app_->parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app_->exit(e);
  }
  return -1;
}

#define COVPLAN_FLAGS_OPTION(T) \
  template Opt Command::Option<T>(const std::string&, T&, const std::string&)
COVPLAN_FLAGS_OPTION(std::string);
COVPLAN_FLAGS_OPTION(int);
COVPLAN_FLAGS_OPTION(unsigned);
COVPLAN_FLAGS_OPTION(long);
COVPLAN_FLAGS_OPTION(unsigned long);
COVPLAN_FLAGS_OPTION(long long);
COVPLAN_FLAGS_OPTION(unsigned long long);
COVPLAN_FLAGS_OPTION(float);
COVPLAN_FLAGS_OPTION(double);
COVPLAN_FLAGS_OPTION(std::vector<std::string>);
COVPLAN_FLAGS_OPTION(std::vector<int>);
COVPLAN_FLAGS_OPTION(std::vector<unsigned>);
COVPLAN_FLAGS_OPTION(std::vector<float>);
COVPLAN_FLAGS_OPTION(std::vector<double>);
#undef COVPLAN_FLAGS_OPTION

}  // namespace covplan::flags
