#include "server/model_manager.h"

#include <gtest/gtest.h>

#include <barrier>
#include <thread>
#include <vector>

#include "core/model/bundle_store.h"
#include "core/model/profile_loader.h"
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
