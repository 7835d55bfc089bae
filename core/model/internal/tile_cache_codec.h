// The tile-cache layer "compressor" of NavLayers and the execution navmesh: layers are kept as
// they are (a building's layers take a few megabytes, shared by every session, and a rebuild
// then costs no decompression).
#ifndef COVPLAN_CORE_MODEL_INTERNAL_TILE_CACHE_CODEC_H_
#define COVPLAN_CORE_MODEL_INTERNAL_TILE_CACHE_CODEC_H_

#include <DetourTileCacheBuilder.h>

#include <cstring>

namespace covplan::internal {

struct StoredAsIs : public dtTileCacheCompressor {
  int maxCompressedSize(const int size) override { return size; }
  dtStatus compress(const unsigned char* in, const int size, unsigned char* out, const int max,
                    int* out_size) override {
    if (size > max) return DT_FAILURE | DT_BUFFER_TOO_SMALL;
    std::memcpy(out, in, static_cast<size_t>(size));
    *out_size = size;
    return DT_SUCCESS;
  }
  dtStatus decompress(const unsigned char* in, const int size, unsigned char* out, const int max,
                      int* out_size) override {
    return compress(in, size, out, max, out_size);
  }
};

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_TILE_CACHE_CODEC_H_
