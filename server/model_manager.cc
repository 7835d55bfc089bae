#include "server/model_manager.h"

#include <google/protobuf/util/json_util.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <optional>
#include <thread>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_format.h"
#include "core/model/bundle_store.h"
#include "core/model/mesh_loader.h"
#include "core/model/profile_loader.h"
#include "core/util/child_process.h"
#include "core/util/file_io.h"
#include "core/util/utf8.h"
#include "server/api_error.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/resource_names.h"

namespace covplan::server {
namespace {

namespace fs = std::filesystem;

std::string NewId(const char* prefix) {
  static std::atomic<uint64_t> counter{0};
  return absl::StrFormat("%s%x%03x", prefix, NowMs(), counter.fetch_add(1) & 0xfff);
}

constexpr size_t kMaxFailureReasonBytes = 4096;

bool SafeFileName(const std::string& f) {
  return !f.empty() && f.size() < 200 && f.find('/') == std::string::npos && f != "." &&
         f != ".." && f.find('\0') == std::string::npos;
}

}  // namespace

ModelManager::ModelManager(JobStore* store, ModelManagerOptions options)
    : store_(store), options_(std::move(options)) {
  upload_dir_ = (fs::path(options_.data_dir) / "uploads").string();
  bundle_dir_ = (fs::path(options_.data_dir) / "bundles").string();
  work_dir_ = (fs::path(options_.data_dir) / "conversions").string();
  if (options_.shared_store) work_dir_ = (fs::path(work_dir_) / options_.replica_id).string();
  for (const auto& d : {upload_dir_, bundle_dir_, work_dir_}) fs::create_directories(d);
  // Uploads a previous process was receiving when it died, and its conversions' work folders:
  // nothing refers to them any more. With other replicas in the same folders, only what is a
  // day old (theirs are in use).
  std::error_code ec;
  const auto old = [&](const fs::directory_entry& e) {
    if (!options_.shared_store) return true;
    const auto written = fs::last_write_time(e.path(), ec);
    return !ec && fs::file_time_type::clock::now() - written > std::chrono::hours(24);
  };
  for (const auto& entry : fs::directory_iterator(upload_dir_, ec)) {
    if (entry.path().filename().string().rfind("receiving-", 0) == 0 && old(entry)) {
      Log(LogLevel::kInfo,
          "removing the partial upload " + entry.path().filename().string() + " of a previous run");
      fs::remove(entry.path(), ec);
    }
  }
  const std::string work_root = (fs::path(options_.data_dir) / "conversions").string();
  for (const auto& entry : fs::directory_iterator(work_root, ec)) {
    if (entry.path() != fs::path(work_dir_) && old(entry)) fs::remove_all(entry.path(), ec);
  }
  // This replica's own folder (a container restarted under the same id): its last run's.
  for (const auto& entry : fs::directory_iterator(work_dir_, ec)) fs::remove_all(entry.path(), ec);
  if (options_.shared_store) {
    RenewAndClaimConversions();
    leases_ = std::thread([this] {
      const auto every = std::chrono::milliseconds(static_cast<int>(options_.lease_s * 250));
      std::unique_lock<std::mutex> lock(mu_);
      while (!leases_cv_.wait_for(lock, every, [&] { return stopping_; })) {
        lock.unlock();
        RenewAndClaimConversions();
        lock.lock();
      }
    });
  } else {
    // Conversions interrupted by a restart are queued again (their uploads are on disk).
    for (const auto& m : store_->ListModels("")) {
      if (m.state() == v1::Model::PENDING || m.state() == v1::Model::CONVERTING) {
        queue_.push_back(m.name());
      }
    }
  }
  for (int i = 0; i < std::max(1, options_.converters); ++i) {
    converters_.emplace_back([this] { ConverterLoop(); });
  }
}

ModelManager::~ModelManager() { Shutdown(); }

std::vector<std::string> ModelManager::MineLocked() const {
  std::vector<std::string> mine(queue_.begin(), queue_.end());
  for (const auto& [name, cancel] : running_) mine.push_back(name);
  return mine;
}

void ModelManager::RenewAndClaimConversions() {
  const int64_t lease_ms = static_cast<int64_t>(options_.lease_s * 1000);
  std::vector<std::string> mine;
  {
    std::lock_guard<std::mutex> lock(mu_);
    mine = MineLocked();
  }
  auto held = store_->RenewConversions(options_.replica_id, mine, NowMs() + lease_ms);
  auto claimed = store_->ClaimConversions(options_.replica_id, NowMs(), lease_ms);
  if (!held.ok() || !claimed.ok()) {
    Log(LogLevel::kWarning,
        "cannot renew or claim conversions: " +
            std::string((held.ok() ? claimed.status() : held.status()).message()));
    return;
  }
  std::lock_guard<std::mutex> lock(mu_);
  // Queued here, but another replica holds it now (this one was too slow to renew): its own.
  queue_.erase(std::remove_if(queue_.begin(), queue_.end(),
                              [&](const std::string& n) {
                                return std::find(mine.begin(), mine.end(), n) != mine.end() &&
                                       !held->count(n);
                              }),
               queue_.end());
  for (const auto& name : *claimed) {
    if (std::find(queue_.begin(), queue_.end(), name) != queue_.end() || running_.count(name)) {
      continue;
    }
    Log(LogLevel::kWarning,
        "model " + name +
            ": its conversion's replica is gone (its lease ran out); converting it "
            "here",
        ProjectOf(name));
    queue_.push_back(name);
    cv_.notify_one();
  }
}

void ModelManager::Shutdown() {
  std::vector<std::string> mine;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return;
    stopping_ = true;
    for (auto& [name, cancel] : running_) *cancel = true;
    mine = MineLocked();
  }
  cv_.notify_all();
  leases_cv_.notify_all();
  for (auto& c : converters_) {
    if (c.joinable()) c.join();
  }
  if (leases_.joinable()) leases_.join();
  // Sharing the store: what this replica was converting or would have converted is given up,
  // for another replica to claim at once (its models stay CONVERTING or PENDING).
  if (options_.shared_store && !mine.empty()) {
    (void)store_->RenewConversions(options_.replica_id, mine, 0);
  }
}

absl::StatusOr<ModelManager::CheckedHeader> ModelManager::CheckHeader(
    const v1::UploadHeader& header) const {
  if (!SafeFileName(header.file_name())) {
    return FieldError("header.file_name", "header.file_name must be a plain file name, like a.ifc",
                      "INVALID_FILE_NAME");
  }
  if (!IsSupportedFormat(header.file_name())) {
    const std::string ext = FileExtension(header.file_name());
    return FieldError("header.file_name",
                      "header.file_name: " +
                          (ext.empty() ? std::string("no file extension")
                                       : "'." + ext + "' is not a model format") +
                          "; its extension selects the importer: " + SupportedFormats() +
                          (ext == "ifczip" ? " (an .ifczip is a zip of one .ifc: unpack it)" : ""),
                      "UNSUPPORTED_FILE_TYPE");
  }
  if (!header.sha256().empty() &&
      (header.sha256().size() != 64 ||
       header.sha256().find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)) {
    return FieldError("header.sha256",
                      "header.sha256 must be empty or 64 hexadecimal digits (the file's SHA-256)",
                      "INVALID_CHECKSUM");
  }
  if (!header.robot().empty() && !IsProfileName(header.robot())) {
    return FieldError("header.robot",
                      "header.robot must be a profile name like spot or asterix, not a path",
                      "INVALID_PROFILE_NAME");
  }
  auto robot = LoadRobotProfile(header.robot().empty() ? "spot" : header.robot());
  if (!robot.ok()) {  // a service names no server paths in its answers
    return FieldError("header.robot",
                      "header.robot: no robot profile '" + header.robot() + "' on this server",
                      "UNKNOWN_PROFILE");
  }
  CheckedHeader out;
  v1::ConversionParams& params = out.params;
  *params.mutable_robot() = *std::move(robot);
  *params.mutable_transform() = header.transform();
  *params.mutable_target() = header.target();
  params.set_doors(header.doors());
  params.set_furniture_targets(header.furniture_targets());
  params.set_site_terrain(header.site_terrain());
  params.mutable_target()->clear_target_file();  // a path on the client means nothing here
  (void)google::protobuf::util::MessageToJsonString(params, &out.params_json);
  return out;
}

absl::StatusOr<std::optional<v1::Model>> ModelManager::FindRetry(const v1::UploadHeader& header,
                                                                 const std::string& sha256,
                                                                 const std::string& params_json) {
  if (header.request_id().empty()) return std::nullopt;
  if (header.request_id().size() > kMaxUploadRequestIdBytes) {
    return FieldError("header.request_id",
                      absl::StrFormat("header.request_id is %d bytes; at most %d (a UUID is 36)",
                                      header.request_id().size(), kMaxUploadRequestIdBytes),
                      "REQUEST_ID_TOO_LONG");
  }
  const std::vector<v1::Model> models = store_->ListModels(header.project_id());
  const auto it = std::find_if(models.begin(), models.end(), [&](const v1::Model& m) {
    return m.request_id() == header.request_id();
  });
  if (it == models.end()) return std::nullopt;
  const v1::Model& earlier = *it;
  auto files = store_->ModelFiles(earlier.name());
  std::string differs;
  if (earlier.file_name() != header.file_name()) {
    differs = "its file was " + earlier.file_name();
  } else if (earlier.size_bytes() != header.size_bytes()) {
    differs = absl::StrFormat("it had %d bytes", earlier.size_bytes());
  } else if (!sha256.empty() && earlier.sha256() != absl::AsciiStrToLower(sha256)) {
    differs = "its bytes differ (another sha256)";
  } else if (!files.ok() || files->second != params_json) {
    differs = "its conversion fields (robot, transform, target, IFC semantics) differ";
  }
  if (differs.empty()) return earlier;
  return RequestIdReused("header.request_id", header.request_id(), "model", earlier.name(),
                         differs);
}

absl::StatusOr<v1::Model> ModelManager::AcceptUpload(const v1::UploadHeader& header,
                                                     const std::string& received_path,
                                                     const std::string& sha256, uint64_t bytes) {
  auto checked = CheckHeader(header);
  if (!checked.ok()) return checked.status();
  // One acceptance at a time: a retry arriving beside its original finds it, and a stored file
  // is never removed (Delete) between its check and its model's row.
  std::lock_guard<std::mutex> accepting(accept_mu_);
  auto retry = FindRetry(header, sha256, checked->params_json);
  if (!retry.ok()) return retry.status();
  if (retry->has_value()) {
    std::error_code ec;
    fs::remove(received_path, ec);
    return **retry;
  }

  v1::Model m;
  const std::string id = NewId("m");
  m.set_name("projects/" + header.project_id() + "/models/" + id);
  m.set_project_id(header.project_id());
  m.set_file_name(header.file_name());
  m.set_size_bytes(bytes);
  m.set_sha256(sha256);
  m.set_robot(checked->params.robot().name());
  m.set_state(v1::Model::PENDING);
  m.set_create_time_unix_ms(NowMs());
  m.set_update_time_unix_ms(m.create_time_unix_ms());
  m.set_request_id(header.request_id());
  // Content-addressed: identical bytes (of one format) are stored once, whoever uploads them.
  const fs::path dir = fs::path(upload_dir_) / "sha256";
  const std::string ext = FileExtension(header.file_name());
  const fs::path final_path = dir / (sha256 + "." + ext);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (fs::exists(final_path, ec) && fs::file_size(final_path, ec) == bytes) {
    fs::remove(received_path, ec);
  } else {
    fs::rename(received_path, final_path, ec);
    if (ec) {
      return WithReason(absl::UnavailableError("cannot store the upload: " + ec.message()),
                        "STORAGE_UNAVAILABLE");
    }
  }
  // Stored relative to the upload folder, so a data dir spelled otherwise at the next start
  // (relative, through a link, moved) still names and counts the same file.
  const std::string stored = (fs::path("sha256") / final_path.filename()).string();
  JobStore::ConversionLease lease;  // sharing the store: this replica converts it
  if (options_.shared_store) {
    lease = {options_.replica_id, NowMs() + static_cast<int64_t>(options_.lease_s * 1000)};
  }
  if (auto s = store_->PutModel(m, stored, checked->params_json, lease); !s.ok()) {
    if (store_->CountModelsWithUpload(stored) == 0) fs::remove(final_path, ec);
    return s;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(m.name());
  }
  cv_.notify_all();
  return m;
}

std::string ModelManager::UploadFile(const std::string& stored) const {
  return fs::path(stored).is_absolute() ? stored : (fs::path(upload_dir_) / stored).string();
}

absl::Status ModelManager::Delete(const std::string& name) {
  std::lock_guard<std::mutex> accepting(accept_mu_);
  auto files = store_->ModelFiles(name);
  if (!files.ok()) return files.status();
  if (auto s = store_->DeleteModel(name); !s.ok()) return s;
  {  // a conversion of it that is running is stopped
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = running_.find(name); it != running_.end()) *it->second = true;
  }
  std::error_code ec;
  const fs::path stored(files->first);
  if (stored.is_relative()) {
    // A stored upload (sha256/<digest>.<ext>) goes with the last model made from it.
    if (store_->CountModelsWithUpload(files->first) == 0) fs::remove(UploadFile(files->first), ec);
  } else if (stored.parent_path().filename() == name.substr(name.rfind('/') + 1)) {
    // .../uploads/<project>/<model>/<file> of earlier versions: that model's own folder only.
    fs::remove_all(stored.parent_path(), ec);
  }
  return absl::OkStatus();  // the bundle stays in the shared cache for identical uploads
}

void ModelManager::ConverterLoop() {
  for (;;) {
    std::string name;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      // Projects take turns: fewest conversions running first, then the project that started
      // one longest ago (never: first), then the oldest upload.
      auto turn = [&](const std::string& n) {
        const std::string project = ProjectOf(n);
        const auto running = converting_.find(project);
        const auto started = last_started_.find(project);
        return std::make_pair(running == converting_.end() ? 0 : running->second,
                              started == last_started_.end() ? 0 : started->second);
      };
      auto pick = queue_.begin();
      for (auto it = queue_.begin(); it != queue_.end(); ++it) {
        if (turn(*it) < turn(*pick)) pick = it;
      }
      name = *pick;
      queue_.erase(pick);
      ++converting_[ProjectOf(name)];
      last_started_[ProjectOf(name)] = ++starts_;
    }
    Convert(name);
    std::lock_guard<std::mutex> lock(mu_);
    if (--converting_[ProjectOf(name)] == 0) converting_.erase(ProjectOf(name));
  }
}

ChildLimits ConversionLimitsFor(const ModelManagerOptions& o, uint64_t file_bytes) {
  ChildLimits l;
  l.timeout_s = std::min(o.conversion_timeout_max_s,
                         o.conversion_timeout_s + o.conversion_seconds_per_mb * file_bytes / 1e6);
  l.cpu_s = l.timeout_s * std::max(1u, std::thread::hardware_concurrency()) + 10;
  l.memory_bytes = o.conversion_memory_bytes;
  l.address_space_bytes = o.conversion_address_space_bytes;
  l.stack_bytes = o.conversion_stack_bytes;
  return l;
}

void ModelManager::Convert(const std::string& name) {
  auto model = store_->GetModel(name);
  auto files = store_->ModelFiles(name);
  if (!model.ok() || !files.ok()) return;  // deleted meanwhile
  // Converted meanwhile (by another replica that held it while this one's lease had run out).
  if (model->state() != v1::Model::PENDING && model->state() != v1::Model::CONVERTING) return;
  files->first = UploadFile(files->first);
  v1::Model m = *model;
  m.set_state(v1::Model::CONVERTING);
  m.set_update_time_unix_ms(NowMs());
  if (!store_->UpdateModel(m).ok()) return;  // deleted meanwhile

  // A folder per attempt: a converter orphaned by a kill -9 of the previous server may still be
  // writing into the last one (its output must not mix with this attempt's).
  const fs::path work =
      fs::path(work_dir_) / absl::StrFormat("%s.%d", m.name().substr(m.name().rfind('/') + 1),
                                            static_cast<long long>(NowMs()));
  std::error_code ec;
  fs::create_directories(work, ec);
  const std::string params_path = (work / "params.json").string();
  (void)WriteFileAtomic(params_path, files->second);
  std::vector<std::string> argv = {options_.converter_binary,
                                   files->first,
                                   "--params",
                                   params_path,
                                   "--cache",
                                   bundle_dir_,
                                   "--max-triangles",
                                   std::to_string(options_.max_triangles),
                                   "--max-target-points",
                                   std::to_string(options_.max_target_points)};
  // Hashed while it was received: the converter need not read the file for its key.
  if (m.sha256().size() == 64) argv.insert(argv.end(), {"--model-sha256", m.sha256()});
  const ChildLimits limits = ConversionLimitsFor(options_, fs::file_size(files->first, ec));
  std::atomic<bool> cancel{false};
  {
    std::lock_guard<std::mutex> lock(mu_);
    cancel = stopping_;
    running_[m.name()] = &cancel;
  }
  const ChildResult r = RunChild(argv, work.string(), limits, &cancel);
  {
    std::lock_guard<std::mutex> lock(mu_);
    running_.erase(m.name());
  }
  // Stopping: the model stays CONVERTING and is redone at the next start. Deleted: gone.
  if (r.cancelled) {
    fs::remove_all(work, ec);
    return;
  }
  v1::BundleManifest manifest;
  if (r.exit_code == 0 && !r.timed_out &&
      google::protobuf::util::JsonStringToMessage(r.out, &manifest).ok()) {
    m.set_state(v1::Model::READY);
    m.set_version(manifest.key());
    *m.mutable_stats() = manifest.stats();
    m.clear_failure_reason();
    Log(LogLevel::kInfo,
        absl::StrFormat("model %s READY: %d triangles, %d target points", m.name(),
                        m.stats().triangle_count(), m.stats().target_point_count()),
        m.project_id());
  } else {
    m.set_state(v1::Model::FAILED);
    // The reason names the upload by its file name, never by where it lies on the server.
    std::string reason = DescribeFailure(r, limits.timeout_s);
    if (r.signal == SIGXCPU) {
      reason =
          absl::StrFormat("the conversion used more than its %.0f s of CPU time", limits.cpu_s);
    } else if (r.signal == SIGKILL && !r.timed_out) {
      reason = absl::StrFormat(
          "the converter was killed (signal 9): past its %.0f s of CPU time, or by the system's "
          "out-of-memory killer",
          limits.cpu_s);
    }
    if (reason.find("bad_alloc") != std::string::npos) {
      reason = absl::StrFormat(
          "the conversion needed more memory than its limit of %d bytes "
          "(--conversion-memory-bytes): %s",
          options_.conversion_memory_bytes, reason);
    }
    for (const auto& [path, name] :
         {std::pair<std::string, std::string>{files->first, m.file_name()},
          {bundle_dir_, "<bundle cache>"},
          {options_.data_dir, "<data dir>"}}) {
      for (size_t at; !path.empty() && (at = reason.find(path)) != std::string::npos;) {
        reason.replace(at, path.size(), name);
      }
    }
    // Converter output may echo the file's bytes: stored as valid UTF-8 (protobuf strings must
    // be, or the stored Model could not be read back), cut to a length.
    m.set_failure_reason(ToValidUtf8(reason, kMaxFailureReasonBytes));
    Log(LogLevel::kWarning, "model " + m.name() + " FAILED: " + m.failure_reason(), m.project_id());
  }
  m.set_update_time_unix_ms(NowMs());
  // Deleted while converting: the result is dropped and the model stays deleted.
  if (auto stored = store_->UpdateModel(m); absl::IsNotFound(stored)) {
    Log(LogLevel::kInfo, "model " + m.name() + " was deleted during its conversion",
        m.project_id());
  } else if (!stored.ok()) {  // the store cannot be written: the next start converts it again
    Log(LogLevel::kWarning,
        "model " + m.name() +
            ": its conversion's result not stored: " + std::string(stored.message()),
        m.project_id());
  }
  fs::remove_all(work, ec);
}

uint64_t ModelManager::cache_bytes() {
  std::lock_guard<std::mutex> lock(mu_);
  return loaded_bytes_;
}

absl::StatusOr<std::shared_ptr<const ModelBundle>> ModelManager::Bundle(const std::string& name) {
  auto m = store_->GetModel(name);
  if (!m.ok()) return m.status();
  if (m->state() != v1::Model::READY) {
    return absl::FailedPreconditionError(
        absl::StrFormat("model %s is %s, not READY%s", name, v1::Model::State_Name(m->state()),
                        m->failure_reason().empty() ? "" : " (" + m->failure_reason() + ")"));
  }
  return BundleByKey(m->version(), name);
}

absl::StatusOr<std::shared_ptr<const ModelBundle>> ModelManager::BundleByKey(
    const std::string& key, const std::string& name) {
  // A key names a folder of the bundle cache: 64 hex digits, never a path.
  if (key.size() != 64 || key.find_first_not_of("0123456789abcdef") != std::string::npos) {
    return absl::NotFoundError("no bundle for " + name);
  }
  {
    std::unique_lock<std::mutex> lock(mu_);
    for (;;) {
      auto it = loaded_.find(key);
      if (it != loaded_.end()) {
        lru_.remove(key);
        lru_.push_front(key);
        Metrics::Global().model_cache_hits.Increment();
        return it->second.bundle;
      }
      if (loading_.insert(key).second) break;  // this caller loads it
      loaded_cv_.wait(lock);  // another one is: its bundle, or its failure (then one retries)
    }
  }
  auto done_loading = absl::MakeCleanup([&] {
    std::lock_guard<std::mutex> lock(mu_);
    loading_.erase(key);
    loaded_cv_.notify_all();
  });
  Metrics::Global().model_cache_misses.Increment();
  const std::string dir = (fs::path(bundle_dir_) / key).string();
  std::error_code ec;
  if (!fs::exists(fs::path(dir) / "manifest.json", ec)) {
    return absl::NotFoundError("the bundle of " + name + " is no longer stored");
  }
  auto bundle = LoadBundle(dir, key);
  if (!bundle.ok())
    return absl::DataLossError("bundle of " + name + ": " + std::string(bundle.status().message()));
  uint64_t bytes = 0;
  for (const auto& f : bundle->manifest.files()) bytes += f.bytes();
  auto shared = std::make_shared<const ModelBundle>(std::move(*bundle));
  std::lock_guard<std::mutex> lock(mu_);
  if (!loaded_.count(key)) {
    loaded_[key] = {shared, bytes};
    lru_.push_front(key);
    loaded_bytes_ += bytes;
    // Evict the least recently used; a bundle a job still holds lives on in its shared_ptr.
    while (loaded_bytes_ > options_.cache_bytes && lru_.size() > 1) {
      const std::string victim = lru_.back();
      lru_.pop_back();
      loaded_bytes_ -= loaded_[victim].bytes;
      loaded_.erase(victim);
    }
  }
  return shared;
}

}  // namespace covplan::server
