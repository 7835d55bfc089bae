// The on-disk ModelBundle and the per-key cache.
//
// A bundle directory holds mesh.bin, targets.bin, occupancy.bt (OctoMap binary),
// distance_field.bin, navmesh.bin and manifest.json (the BundleManifest as JSON, with each
// file's sha256 and size). Files are written atomically and the manifest last, so a bundle
// is either complete or has no valid manifest. Loading verifies format version, key and every
// checksum: a corrupt, truncated or foreign bundle is an error (DataLoss / FailedPrecondition),
// never trusted.
//
// The cache stores bundles under <root>/<key>/; LoadOrConvert loads the bundle whose key
// matches, and converts (and stores) only when there is none or it fails verification.
#ifndef COVPLAN_CORE_MODEL_BUNDLE_STORE_H_
#define COVPLAN_CORE_MODEL_BUNDLE_STORE_H_

#include <string>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"

namespace covplan {

absl::Status SaveBundle(ModelBundle& bundle, const std::string& dir);

// expected_key empty = accept any key (a bundle inspected by its directory alone).
absl::StatusOr<ModelBundle> LoadBundle(const std::string& dir, const std::string& expected_key);

struct CachedBundle {
  ModelBundle bundle;
  std::string dir;
  bool cache_hit = false;
};

// The cached bundle of `key` under cache_root: NotFound when there is none, the verification's
// error when it is unusable.
absl::StatusOr<CachedBundle> LoadCached(const std::string& key, const std::string& cache_root,
                                        Context& ctx);

// The cached bundle of the model converted with params, converted and cached now when there is
// none. `model_sha256`: the file's hex sha256 when the caller knows it (DigestConversion).
absl::StatusOr<CachedBundle> LoadOrConvert(const std::string& model_path,
                                           const v1::ConversionParams& params,
                                           const std::string& cache_root, Context& ctx,
                                           const ConversionLimits& limits = {},
                                           const std::string& model_sha256 = "");

// The conversion part of LoadOrConvert: converts the model and stores its bundle under
// cache_root/digest.key (digest = DigestConversion(model_path, params), computed by the caller).
absl::StatusOr<CachedBundle> ConvertIntoCache(const std::string& model_path,
                                              const ConversionDigest& digest,
                                              const v1::ConversionParams& params,
                                              const std::string& cache_root, Context& ctx,
                                              const ConversionLimits& limits = {});

// The manifest (or any message) as pretty JSON with proto field names.
std::string ManifestJson(const v1::BundleManifest& manifest);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_BUNDLE_STORE_H_
