#include "server/model_manager.h"

#include <gtest/gtest.h>

#include <barrier>
#include <filesystem>
#include <thread>
#include <vector>

#include "core/model/bundle_store.h"
#include "core/model/profile_loader.h"
#include "core/util/file_io.h"
#include "core/util/sha256.h"
#include "server/job_store.h"
#include "tests/support/test_meshes.h"

namespace covplan::server {
namespace {

// A ModelManager over a fresh job store in `data`, with one converter.
struct Manager {
  explicit Manager(const std::string& data) {
    auto opened = JobStore::Open(data + "/covplan.sqlite");
    EXPECT_TRUE(opened.ok()) << opened.status();
    store = *std::move(opened);
    ModelManagerOptions options;
    options.data_dir = data;
    options.converters = 1;
    models = std::make_unique<ModelManager>(store.get(), options);
  }
  std::unique_ptr<JobStore> store;
  std::unique_ptr<ModelManager> models;
};

// Identical bytes are stored once, named relative to uploads/ (so a data dir spelled otherwise
// at the next start still finds and counts them), and go with the last model made of them; a
// deletion never removes more than its model's own files.
TEST(ModelManager, UploadsAreStoredOnceAndGoWithTheirLastModel) {
  const std::string data = testing_util::FreshDir("model_manager_uploads");
  Manager manager(data);
  const std::string bytes = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const std::string digest = Sha256Hex(bytes);
  std::vector<std::string> names;
  for (int i = 0; i < 2; ++i) {
    const std::string received = data + "/uploads/receiving-" + std::to_string(i);
    ASSERT_TRUE(WriteFileAtomic(received, bytes).ok());
    v1::UploadHeader h;
    h.set_project_id(i == 0 ? "p" : "q");
    h.set_file_name("tri.obj");
    h.set_size_bytes(bytes.size());
    auto m = manager.models->AcceptUpload(h, received, digest, bytes.size());
    ASSERT_TRUE(m.ok()) << m.status();
    names.push_back(m->name());
    EXPECT_EQ(manager.store->ModelFiles(m->name())->first, "sha256/" + digest + ".obj");
  }
  const std::string stored = data + "/uploads/sha256/" + digest + ".obj";
  EXPECT_TRUE(std::filesystem::exists(stored));
  // A model of an earlier version, its upload named by an absolute path to another folder.
  std::filesystem::create_directories(data + "/uploads/p/legacy");
  ASSERT_TRUE(WriteFileAtomic(data + "/uploads/p/legacy/old.obj", bytes).ok());
  v1::Model legacy;
  legacy.set_name("projects/p/models/legacy");
  legacy.set_project_id("p");
  ASSERT_TRUE(manager.store->PutModel(legacy, data + "/uploads/p/legacy/old.obj", "{}").ok());
  v1::Model odd;  // an absolute path into the shared folder: never a folder to remove
  odd.set_name("projects/p/models/odd");
  odd.set_project_id("p");
  ASSERT_TRUE(manager.store->PutModel(odd, stored, "{}").ok());

  ASSERT_TRUE(manager.models->Delete("projects/p/models/odd").ok());
  EXPECT_TRUE(std::filesystem::exists(stored)) << "a deletion removed the shared folder";
  ASSERT_TRUE(manager.models->Delete("projects/p/models/legacy").ok());
  EXPECT_FALSE(std::filesystem::exists(data + "/uploads/p/legacy"));
  ASSERT_TRUE(manager.models->Delete(names[0]).ok());
  EXPECT_TRUE(std::filesystem::exists(stored)) << "still used by " << names[1];
  ASSERT_TRUE(manager.models->Delete(names[1]).ok());
  EXPECT_FALSE(std::filesystem::exists(stored));
}

// Callers that ask for the same cold bundle at once get one load and one copy.
TEST(ModelManager, ConcurrentCallersOfAColdBundleShareOneLoad) {
  const std::string data = testing_util::FreshDir("model_manager_single_flight");
  v1::ConversionParams params;
  *params.mutable_robot() = *LoadRobotProfile("spot");
  Context ctx;
  auto converted = LoadOrConvert(testing_util::DataPath("artificial_building.obj"), params,
                                 data + "/bundles", ctx);
  ASSERT_TRUE(converted.ok()) << converted.status();
  const std::string key = converted->bundle.manifest.key();
  Manager manager(data);
  ModelManager& models = *manager.models;

  constexpr int kCallers = 6;
  std::barrier start(kCallers);
  std::vector<std::shared_ptr<const ModelBundle>> got(kCallers);
  std::vector<std::thread> callers;
  for (int i = 0; i < kCallers; ++i) {
    callers.emplace_back([&, i] {
      start.arrive_and_wait();
      auto b = models.BundleByKey(key, "projects/p/models/m");
      EXPECT_TRUE(b.ok()) << b.status();
      if (b.ok()) got[i] = *b;
    });
  }
  for (auto& t : callers) t.join();
  for (int i = 1; i < kCallers; ++i) {
    EXPECT_EQ(got[i].get(), got[0].get()) << "caller " << i << " loaded a copy of its own";
  }
  uint64_t bytes = 0;
  for (const auto& f : got[0]->manifest.files()) bytes += f.bytes();
  EXPECT_EQ(models.cache_bytes(), bytes) << "one bundle in the cache";
}

// A bundle that cannot be loaded fails every caller, and a later caller tries again.
TEST(ModelManager, AMissingBundleFailsEachCaller) {
  const std::string data = testing_util::FreshDir("model_manager_missing");
  Manager manager(data);
  ModelManager& models = *manager.models;
  const std::string key(64, 'a');
  std::vector<std::thread> callers;
  for (int i = 0; i < 4; ++i) {
    callers.emplace_back([&] {
      EXPECT_EQ(models.BundleByKey(key, "m").status().code(), absl::StatusCode::kNotFound);
    });
  }
  for (auto& t : callers) t.join();
  EXPECT_EQ(models.BundleByKey(key, "m").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace covplan::server
