#include "tests/support/postgres_server.h"

#include <fcntl.h>
#include <grp.h>
#include <libpq-fe.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"

namespace covplan::testing_util {
namespace {

namespace fs = std::filesystem;

// The newest /usr/lib/postgresql/<version>/bin with an initdb, or COVPLAN_PG_BINDIR.
std::string FindBinDir() {
  if (const char* dir = std::getenv("COVPLAN_PG_BINDIR"); dir != nullptr && *dir != '\0') {
    return dir;
  }
  std::string best;
  int best_version = -1;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/usr/lib/postgresql", ec)) {
    const std::string version = entry.path().filename().string();
    if (!fs::exists(entry.path() / "bin" / "initdb")) continue;
    const int v = std::atoi(version.c_str());
    if (v > best_version) {
      best_version = v;
      best = (entry.path() / "bin").string();
    }
  }
  return best;
}

int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  close(fd);
  return port;
}

// Forks `argv` as user uid/gid (when non-zero), output appended to `log`; dies with the test.
pid_t Spawn(const std::vector<std::string>& argv, uid_t uid, gid_t gid, const std::string& log) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd >= 0) {
    dup2(fd, 1);
    dup2(fd, 2);
  }
  if (uid != 0) {
    if (setgroups(0, nullptr) != 0 || setgid(gid) != 0 || setuid(uid) != 0) _exit(126);
  }
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // after setuid, which clears it
  if (getppid() != parent) _exit(127);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  execv(args[0], args.data());
  _exit(127);
}

std::string Tail(const std::string& path) {
  std::ifstream in(path);
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  return text.size() > 2000 ? text.substr(text.size() - 2000) : text;
}

}  // namespace

absl::StatusOr<std::unique_ptr<TestPostgres>> TestPostgres::Start() {
  std::unique_ptr<TestPostgres> pg(new TestPostgres());
  pg->bin_dir_ = FindBinDir();
  if (pg->bin_dir_.empty()) {
    return absl::UnavailableError(
        "no PostgreSQL server binaries (/usr/lib/postgresql/<version>/bin/initdb): install "
        "Debian's postgresql-15 (scripts/install-deps.sh does) or set COVPLAN_PG_BINDIR");
  }
  char folder[] = "/tmp/covplan-pg-XXXXXX";
  if (mkdtemp(folder) == nullptr) return absl::UnavailableError("mkdtemp under /tmp failed");
  const std::string root = folder;
  pg->data_dir_ = root + "/data";
  pg->log_path_ = root + "/server.log";
  if (geteuid() == 0) {  // PostgreSQL will not run as root
    const passwd* user = getpwnam("postgres");
    if (user == nullptr) user = getpwnam("nobody");
    if (user == nullptr) return absl::UnavailableError("running as root, and no user postgres");
    pg->uid_ = user->pw_uid;
    pg->gid_ = user->pw_gid;
    if (chown(folder, pg->uid_, pg->gid_) != 0) {
      return absl::UnavailableError(absl::StrCat("cannot give ", root, " to user postgres"));
    }
  }
  const pid_t initdb = Spawn({pg->bin_dir_ + "/initdb", "-D", pg->data_dir_, "-U", "covplan", "-A",
                              "trust", "-E", "UTF8", "--no-locale", "--no-sync"},
                             pg->uid_, pg->gid_, pg->log_path_);
  int status = 0;
  waitpid(initdb, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return absl::UnavailableError(
        absl::StrCat("initdb failed (status ", status, "): ", Tail(pg->log_path_)));
  }
  absl::Status started;
  for (int attempt = 0; attempt < 3; ++attempt) {  // a port taken in between: another one
    pg->port_ = FreePort();
    started = pg->Run();
    if (started.ok()) return pg;
  }
  return started;
}

TestPostgres* TestPostgres::Shared(std::string* error) {
  // Stopped and its folder removed when the test process exits.
  static absl::StatusOr<std::unique_ptr<TestPostgres>>* shared = nullptr;
  if (shared == nullptr) {
    shared = new absl::StatusOr<std::unique_ptr<TestPostgres>>(Start());
    std::atexit([] {
      delete shared;
      shared = nullptr;
    });
  }
  if (!shared->ok()) {
    if (error != nullptr) *error = std::string(shared->status().message());
    return nullptr;
  }
  return shared->value().get();
}

absl::Status TestPostgres::Run() {
  pid_ = Spawn({bin_dir_ + "/postgres", "-D", data_dir_, "-p", std::to_string(port_), "-c",
                "listen_addresses=127.0.0.1", "-c", "unix_socket_directories=", "-c", "fsync=off",
                "-c", "max_connections=200"},
               uid_, gid_, log_path_);
  const std::string uri = Uri("postgres");
  for (int i = 0; i < 300; ++i) {  // 30 s
    if (PQping(uri.c_str()) == PQPING_OK) return absl::OkStatus();
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return absl::UnavailableError(
          absl::StrCat("the PostgreSQL server exited (status ", status, "): ", Tail(log_path_)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  Stop();
  return absl::UnavailableError("the PostgreSQL server did not accept connections in 30 s: " +
                                Tail(log_path_));
}

void TestPostgres::Stop() {
  if (pid_ <= 0) return;
  kill(pid_, SIGINT);  // fast shutdown
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
}

absl::Status TestPostgres::Restart() {
  Stop();
  return Run();
}

TestPostgres::~TestPostgres() {
  Stop();
  std::error_code ec;
  fs::remove_all(fs::path(data_dir_).parent_path(), ec);
}

std::string TestPostgres::Uri(const std::string& database) const {
  return absl::StrCat("postgresql://covplan@127.0.0.1:", port_, "/", database);
}

absl::StatusOr<std::string> TestPostgres::NewDatabase(const std::string& name) {
  std::string db;
  for (char c : name) db += std::isalnum(static_cast<unsigned char>(c)) ? std::tolower(c) : '_';
  PGconn* conn = PQconnectdb(Uri("postgres").c_str());
  std::string error;
  if (PQstatus(conn) != CONNECTION_OK) {
    error = PQerrorMessage(conn);
  } else {
    PQsetNoticeProcessor(
        conn, [](void*, const char*) {}, nullptr);
    for (const std::string& sql :
         {"DROP DATABASE IF EXISTS " + db + " WITH (FORCE)", "CREATE DATABASE " + db}) {
      PGresult* r = PQexec(conn, sql.c_str());
      if (PQresultStatus(r) != PGRES_COMMAND_OK) error = PQresultErrorMessage(r);
      PQclear(r);
      if (!error.empty()) break;
    }
  }
  PQfinish(conn);
  if (!error.empty()) return absl::UnavailableError("create database " + db + ": " + error);
  return Uri(db);
}

}  // namespace covplan::testing_util
