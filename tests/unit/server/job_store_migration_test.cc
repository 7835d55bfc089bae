// The job store's schema versions (server/job_store.h): a fresh file gets the latest, a store
// from before versioning is brought up to it with its rows, and a newer store is refused.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <string>

#include "server/job_store.h"
#include "tests/support/test_meshes.h"

namespace covplan::server {
namespace {

void Sql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

bool HasIndex(const std::string& path, const std::string& index) {
  sqlite3* db = nullptr;
  sqlite3_open(path.c_str(), &db);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "SELECT 1 FROM sqlite_master WHERE type = 'index' AND name = ?", -1, &st,
                     nullptr);
  sqlite3_bind_text(st, 1, index.c_str(), -1, SQLITE_TRANSIENT);
  const bool found = sqlite3_step(st) == SQLITE_ROW;
  sqlite3_finalize(st);
  sqlite3_close(db);
  return found;
}

TEST(JobStoreSchema, AFreshStoreHasTheLatestVersion) {
  const std::string path = testing_util::FreshDir("schema_fresh") + "/covplan.sqlite";
  auto store = JobStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_EQ((*store)->schema_version(), JobStore::LatestSchemaVersion());
  EXPECT_GE(JobStore::LatestSchemaVersion(), 2);
  store->reset();
  EXPECT_TRUE(HasIndex(path, "models_by_upload"));
  auto again = JobStore::Open(path);  // opening again changes nothing
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ((*again)->schema_version(), JobStore::LatestSchemaVersion());
}

TEST(JobStoreSchema, AStoreFromBeforeVersioningIsMigratedWithItsRows) {
  const std::string path = testing_util::FreshDir("schema_old") + "/covplan.sqlite";
  // The tables as the store made them before it had versions (user_version 0), with a model.
  v1::Model m;
  m.set_name("projects/p/models/m1");
  m.set_project_id("p");
  Sql(
      path,
      "CREATE TABLE models (name TEXT PRIMARY KEY, project TEXT NOT NULL, message BLOB NOT NULL, "
      "upload_path TEXT NOT NULL, params_json TEXT NOT NULL);"
      "CREATE TABLE jobs (name TEXT PRIMARY KEY, project TEXT NOT NULL, state INTEGER NOT NULL, "
      "request_id TEXT NOT NULL, created INTEGER NOT NULL, message BLOB NOT NULL);"
      "CREATE TABLE sessions (id TEXT PRIMARY KEY, job TEXT NOT NULL, message BLOB NOT NULL);"
      "INSERT INTO models VALUES ('projects/p/models/m1', 'p', x'" +
          [&] {
            std::string hex;
            for (unsigned char c : m.SerializeAsString()) {
              static const char* kHex = "0123456789abcdef";
              hex += kHex[c >> 4];
              hex += kHex[c & 15];
            }
            return hex;
          }() +
          "', '/old/uploads/p/m1/a.obj', '{}');");
  auto store = JobStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_EQ((*store)->schema_version(), JobStore::LatestSchemaVersion());
  auto back = (*store)->GetModel("projects/p/models/m1");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->project_id(), "p");
  EXPECT_EQ((*store)->ModelFiles("projects/p/models/m1")->first, "/old/uploads/p/m1/a.obj");
  EXPECT_TRUE((*store)->ListTokens("").empty());  // the tables it lacked were made
  store->reset();
  EXPECT_TRUE(HasIndex(path, "jobs_by_request_id"));
}

TEST(JobStoreSchema, AStoreOfANewerSchemaIsRefusedUntouched) {
  const std::string path = testing_util::FreshDir("schema_newer") + "/covplan.sqlite";
  Sql(path, "CREATE TABLE future (x INTEGER); PRAGMA user_version = 999;");
  auto store = JobStore::Open(path);
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition) << store.status();
  EXPECT_NE(store.status().message().find("newer covplan-server"), std::string::npos);
  EXPECT_FALSE(HasIndex(path, "models_by_upload"));
}

}  // namespace
}  // namespace covplan::server
