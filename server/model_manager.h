// ModelManager: a project's models. Uploads are stored under <data>/uploads, converted
// asynchronously by `converters` threads, each running `covplan-convert` (server/converter_main.cc)
// as a child process under limits (wall clock scaled by the file's size, CPU time, memory,
// address space, stack: core/util/child_process.h) into
// the shared bundle cache <data>/bundles (so the same bytes and parameters are converted once,
// across projects too), and loaded for jobs through an in-memory LRU charged by bundle bytes.
// A crashed, hung or failed conversion marks the model FAILED with the reason. Projects take
// turns: a free converter takes a model of the project with the fewest conversions running,
// among those the one whose last conversion started longest ago, so one project's uploads
// cannot hold the converters while another's wait.
#ifndef COVPLAN_SERVER_MODEL_MANAGER_H_
#define COVPLAN_SERVER_MODEL_MANAGER_H_

#include <atomic>
#include <condition_variable>
#include <deque>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/model/model_bundle.h"
#include "core/util/child_process.h"
#include "server/job_store.h"

namespace covplan::server {

struct ModelManagerOptions {
  std::string data_dir;
  std::string converter_binary;  // the `covplan-convert` executable
  uint64_t cache_bytes = 4ull << 30;
  // A conversion may take conversion_timeout_s plus conversion_seconds_per_mb for each MB of the
  // upload, at most conversion_timeout_max_s; its CPU time is capped at that times the
  // machine's hardware threads (what ends a converter nobody waits on).
  double conversion_timeout_s = 300;
  double conversion_seconds_per_mb = 10;
  double conversion_timeout_max_s = 3600;
  // Passed to the converter: larger models FAIL with the limit named in the reason.
  uint64_t max_triangles = 20'000'000;
  uint64_t max_target_points = 5'000'000;
  // Memory one conversion may write to (the 15,000 m² benchmark building peaks at 2.7 GB).
  uint64_t conversion_memory_bytes = 8ull << 30;
  // Its address space, reserved mappings too: web-ifc's WebAssembly memory reserves ~10 GB.
  uint64_t conversion_address_space_bytes = 32ull << 30;
  uint64_t conversion_stack_bytes = 64ull << 20;
  int converters = 2;
  // Replicas sharing the job store and the data directory (job_manager.h): each works in its
  // own conversions/<replica_id>/ folder; a start removes only what is a day old of the others'
  // partial uploads and work folders. The replica that accepts an upload holds a lease on its
  // conversion (lease_s, renewed every quarter of it); a conversion whose lease runs out (its
  // replica died) is claimed and run by another, and a replica that stops gives its queued and
  // running conversions up at once. Alone (shared_store false): a start removes every partial
  // upload and work folder and converts again what was PENDING or CONVERTING.
  bool shared_store = false;
  std::string replica_id;
  double lease_s = 10;
};

// The limits the converter of a file of file_bytes runs under.
ChildLimits ConversionLimitsFor(const ModelManagerOptions& options, uint64_t file_bytes);

inline constexpr size_t kMaxUploadRequestIdBytes = 128;

class ModelManager {
 public:
  ModelManager(JobStore* store, ModelManagerOptions options);
  ~ModelManager();

  // The header's conversion fields as the model keeps them (its robot profile loaded), and as
  // stored (the retry check compares that JSON).
  struct CheckedHeader {
    v1::ConversionParams params;
    std::string params_json;
  };
  // INVALID_ARGUMENT (with the field and a reason, api_error.h) unless the header's file name,
  // format (by extension), sha256 and robot can be taken: checked before a byte is received.
  absl::StatusOr<CheckedHeader> CheckHeader(const v1::UploadHeader& header) const;
  // The model an earlier upload with the header's request_id made, when this upload is the same
  // (file name, size, conversion fields `params_json` from CheckHeader, and `sha256` when not
  // empty); nullopt without a
  // request_id or an earlier upload with it; ALREADY_EXISTS (REQUEST_ID_REUSED) when that upload
  // was another.
  absl::StatusOr<std::optional<v1::Model>> FindRetry(const v1::UploadHeader& header,
                                                     const std::string& sha256,
                                                     const std::string& params_json);
  // Takes an uploaded file (already received into `received_path`, checked against the
  // header's size and sha256) and queues its conversion (CheckHeader first). A retry (FindRetry)
  // answers with the earlier model; bytes already stored (by any project) are not stored again:
  // uploads live at <data>/uploads/sha256/<sha256>.<ext> while a model uses them (stored as
  // that path relative to uploads/).
  absl::StatusOr<v1::Model> AcceptUpload(const v1::UploadHeader& header,
                                         const std::string& received_path,
                                         const std::string& sha256, uint64_t bytes);
  absl::StatusOr<v1::Model> Get(const std::string& name) { return store_->GetModel(name); }
  std::vector<v1::Model> List(const std::string& project) { return store_->ListModels(project); }
  absl::Status Delete(const std::string& name);
  // The READY model's bundle (FailedPrecondition while it is not READY).
  absl::StatusOr<std::shared_ptr<const ModelBundle>> Bundle(const std::string& name);
  // The bundle with this key (a Model's version, a Plan's model_key) from the shared cache,
  // whether or not a model still names it: a deleted model's plans stay executable. `name`
  // is for messages. NotFound when the cache has no such bundle.
  absl::StatusOr<std::shared_ptr<const ModelBundle>> BundleByKey(const std::string& key,
                                                                 const std::string& name);

  const std::string& upload_dir() const { return upload_dir_; }
  uint64_t cache_bytes();  // bundles held in memory now
  void Shutdown();

 private:
  void ConverterLoop();
  void Convert(const std::string& name);
  // Shared store: renews the leases of the conversions queued or running here and claims (and
  // queues) those whose lease ran out (see ModelManagerOptions).
  void RenewAndClaimConversions();
  std::vector<std::string> MineLocked() const;  // queued and running here

  JobStore* store_;
  ModelManagerOptions options_;
  std::string upload_dir_, bundle_dir_, work_dir_;
  // The file of a stored upload path: relative ones (sha256/<digest>.<ext>) are in uploads/.
  std::string UploadFile(const std::string& stored) const;
  std::mutex accept_mu_;  // acceptances and deletions, one at a time (before mu_)
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> queue_;
  bool stopping_ = false;
  // The cancel flag of each conversion running, by model name: set by Shutdown (the model
  // stays CONVERTING, redone at the next start) and by Delete (its result is not wanted).
  std::map<std::string, std::atomic<bool>*> running_;
  std::vector<std::thread> converters_;
  std::thread leases_;  // shared store: RenewAndClaimConversions every lease_s / 4
  std::condition_variable leases_cv_;
  std::map<std::string, int> converting_;         // conversions running, by project
  std::map<std::string, uint64_t> last_started_;  // by project: the value of starts_ then
  uint64_t starts_ = 0;
  // LRU of loaded bundles by key.
  struct Cached {
    std::shared_ptr<const ModelBundle> bundle;
    uint64_t bytes;
  };
  std::list<std::string> lru_;  // most recent first
  std::map<std::string, Cached> loaded_;
  uint64_t loaded_bytes_ = 0;
  // Keys a caller is loading from disk; the callers wanting the same key wait on loaded_cv_
  // for it instead of loading their own copy.
  std::set<std::string> loading_;
  std::condition_variable loaded_cv_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_MODEL_MANAGER_H_
