// safetensors: the weight container of PyTorch checkpoints and of pointact's device model. Files are
// memory-mapped read-only and every header field is validated before a byte of data is trusted; errors
// name the file and the tensor. Sharded checkpoints are read through model.safetensors.index.json.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pointact::models {

enum class DType : std::uint8_t { kF32, kBF16, kF16, kI8, kI32 };

const char* dtype_name(DType dtype);  ///< "F32", "BF16", "F16", "I8", "I32" (the safetensors spellings)
std::size_t dtype_bytes(DType dtype);

struct TensorView {
  std::string name;
  DType dtype = DType::kF32;
  std::vector<std::int64_t> shape;
  const void* data = nullptr;  ///< inside the mapping; aligned to the element size only
  std::size_t bytes = 0;
  std::int64_t numel() const;
  std::string describe() const;  ///< e.g. "F32 [1536, 2048]"
};

/// One memory-mapped .safetensors file.
class SafetensorsFile {
 public:
  /// Maps and validates `path`; on failure returns nullptr and sets *error (file and tensor named).
  static std::unique_ptr<SafetensorsFile> open(const std::string& path, std::string* error);
  ~SafetensorsFile();
  SafetensorsFile(const SafetensorsFile&) = delete;
  SafetensorsFile& operator=(const SafetensorsFile&) = delete;

  const std::string& path() const { return path_; }
  const std::vector<TensorView>& tensors() const { return tensors_; }
  const TensorView* find(const std::string& name) const;
  const std::map<std::string, std::string>& metadata() const { return metadata_; }

 private:
  SafetensorsFile() = default;
  std::string path_;
  void* map_ = nullptr;
  std::size_t map_bytes_ = 0;
  std::vector<TensorView> tensors_;
  std::map<std::string, std::size_t> index_;
  std::map<std::string, std::string> metadata_;
};

/// A checkpoint: one .safetensors file, or a folder / index.json naming shards.
class Checkpoint {
 public:
  /// `path`: a .safetensors file, a model.safetensors.index.json, or a folder holding either.
  static std::unique_ptr<Checkpoint> open(const std::string& path, std::string* error);

  const TensorView* find(const std::string& name) const;
  /// All tensors of all shards, in shard order.
  std::vector<const TensorView*> tensors() const;
  const std::vector<std::unique_ptr<SafetensorsFile>>& shards() const { return shards_; }

 private:
  std::vector<std::unique_ptr<SafetensorsFile>> shards_;
  std::map<std::string, const TensorView*> by_name_;
};

struct TensorToWrite {
  std::string name;
  DType dtype = DType::kF32;
  std::vector<std::int64_t> shape;
  const void* data = nullptr;  ///< numel × dtype_bytes bytes
};

/// Writes a spec-conformant file (contiguous data, header padded to 8 bytes, tensors ordered by
/// descending element size so each is aligned to its element size). Empty string on success.
std::string write_safetensors(const std::string& path, const std::vector<TensorToWrite>& tensors,
                              const std::map<std::string, std::string>& metadata);

}  // namespace pointact::models
