#include "pointact/models/safetensors.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "pointact/core/durable_file.h"
#include "pointact/core/json_read.h"
#include "pointact/core/json_writer.h"

namespace pointact::models {
namespace {

// The reference implementation refuses headers above 100 MB; so do we, before parsing.
constexpr std::uint64_t kMaxHeaderBytes = 100'000'000;

bool parse_dtype(const std::string& s, DType* out) {
  if (s == "F32") {
    *out = DType::kF32;
  } else if (s == "BF16") {
    *out = DType::kBF16;
  } else if (s == "F16") {
    *out = DType::kF16;
  } else if (s == "I8") {
    *out = DType::kI8;
  } else if (s == "I32") {
    *out = DType::kI32;
  } else {
    return false;
  }
  return true;
}

// A JSON integer ≥ 0 (not 1.0, not "1", not -1).
bool parse_u64(const core::Json& n, std::uint64_t* out) {
  if (!n.is_number_unsigned()) return false;
  *out = n.get<std::uint64_t>();
  return true;
}

std::string shape_string(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

}  // namespace

const char* dtype_name(DType d) {
  switch (d) {
    case DType::kF32:
      return "F32";
    case DType::kBF16:
      return "BF16";
    case DType::kF16:
      return "F16";
    case DType::kI8:
      return "I8";
    case DType::kI32:
      return "I32";
  }
  return "?";
}

std::size_t dtype_bytes(DType d) {
  switch (d) {
    case DType::kF32:
    case DType::kI32:
      return 4;
    case DType::kBF16:
    case DType::kF16:
      return 2;
    case DType::kI8:
      return 1;
  }
  return 0;
}

std::int64_t TensorView::numel() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::string TensorView::describe() const { return std::string(dtype_name(dtype)) + " " + shape_string(shape); }

std::unique_ptr<SafetensorsFile> SafetensorsFile::open(const std::string& path, std::string* error) {
  std::unique_ptr<SafetensorsFile> f(new SafetensorsFile());
  f->path_ = path;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return nullptr;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    *error = path + ": cannot stat: " + std::strerror(errno);
    ::close(fd);
    return nullptr;
  }
  const auto file_bytes = static_cast<std::uint64_t>(st.st_size);
  if (file_bytes < 8) {
    ::close(fd);
    *error = path + ": truncated: " + std::to_string(file_bytes) + " bytes, less than the 8-byte header length";
    return nullptr;
  }
  void* map = ::mmap(nullptr, file_bytes, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) {
    *error = path + ": cannot mmap: " + std::strerror(errno);
    return nullptr;
  }
  f->map_ = map;
  f->map_bytes_ = file_bytes;
  const auto* bytes = static_cast<const unsigned char*>(map);
  std::uint64_t header_bytes = 0;
  for (int i = 7; i >= 0; --i) header_bytes = (header_bytes << 8) | bytes[i];  // little-endian u64
  if (header_bytes > kMaxHeaderBytes) {
    *error = path + ": header length " + std::to_string(header_bytes) +
             " exceeds the 100 MB limit (not a safetensors "
             "file, or corrupt)";
    return nullptr;
  }
  if (header_bytes > file_bytes - 8) {
    *error = path + ": truncated: header length " + std::to_string(header_bytes) + " but only " +
             std::to_string(file_bytes - 8) + " bytes follow";
    return nullptr;
  }
  const std::string header(reinterpret_cast<const char*>(bytes + 8), header_bytes);
  const std::uint64_t data_bytes = file_bytes - 8 - header_bytes;
  const unsigned char* data = bytes + 8 + header_bytes;

  core::Json root;
  if (const Status parsed = core::parse_json(header, path + ": header", &root); !parsed.is_ok()) {
    *error = parsed.message();
    return nullptr;
  }
  if (!root.is_object()) {
    *error = path + ": header is not a JSON object";
    return nullptr;
  }
  for (const auto& [name, v] : root.items()) {
    if (name == "__metadata__") {
      if (!v.is_object()) {
        *error = path + ": __metadata__ is not an object of strings";
        return nullptr;
      }
      for (const auto& [key, value] : v.items()) {
        if (!value.is_string()) {
          *error = path + ": __metadata__ entry '" + key + "' is not a string";
          return nullptr;
        }
        f->metadata_[key] = value.get<std::string>();
      }
      continue;
    }
    const std::string where = path + ": tensor '" + name + "': ";
    if (!v.is_object() || !v.contains("dtype") || !v.contains("shape") || !v.contains("data_offsets")) {
      *error = where + "expected {dtype, shape, data_offsets}";
      return nullptr;
    }
    TensorView t;
    t.name = name;
    const core::Json& dtype = v["dtype"];
    if (!dtype.is_string() || !parse_dtype(dtype.get<std::string>(), &t.dtype)) {
      *error = where + "dtype " + (dtype.is_string() ? "'" + dtype.get<std::string>() + "'" : dtype.dump()) +
               " is not supported (expected F32, BF16, F16 or I8)";
      return nullptr;
    }
    if (!v["shape"].is_array()) {
      *error = where + "shape is not a list";
      return nullptr;
    }
    std::uint64_t numel = 1;
    for (const auto& d : v["shape"]) {
      std::uint64_t dim = 0;
      if (!parse_u64(d, &dim) || dim > (std::uint64_t{1} << 40)) {
        *error = where + "shape entry is not a non-negative integer";
        return nullptr;
      }
      t.shape.push_back(static_cast<std::int64_t>(dim));
      if (dim != 0 && numel > std::numeric_limits<std::uint64_t>::max() / dim / 8) {
        *error = where + "shape " + shape_string(t.shape) + " overflows";
        return nullptr;
      }
      numel *= dim;
    }
    std::uint64_t begin = 0, end = 0;
    const core::Json& offsets = v["data_offsets"];
    if (!offsets.is_array() || offsets.size() != 2 || !parse_u64(offsets[0], &begin) || !parse_u64(offsets[1], &end) ||
        begin > end) {
      *error = where + "data_offsets must be [begin, end] with begin <= end";
      return nullptr;
    }
    const std::uint64_t want = numel * dtype_bytes(t.dtype);
    if (end - begin != want) {
      *error = where + t.describe() + " needs " + std::to_string(want) + " bytes but data_offsets [" +
               std::to_string(begin) + ", " + std::to_string(end) + "] hold " + std::to_string(end - begin);
      return nullptr;
    }
    if (end > data_bytes) {
      *error = where + "data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) +
               "] run past the end of the data (" + std::to_string(data_bytes) + " bytes): truncated file";
      return nullptr;
    }
    // The kernels read elements in place from the mapping (page aligned), so each tensor must start on a
    // multiple of its element size; the format allows otherwise, writers (ours, PyTorch's) never do it.
    if ((8 + header_bytes + begin) % dtype_bytes(t.dtype) != 0) {
      *error = where + "data at file offset " + std::to_string(8 + header_bytes + begin) + " is not aligned to its " +
               std::to_string(dtype_bytes(t.dtype)) + "-byte elements";
      return nullptr;
    }
    t.data = data + begin;
    t.bytes = static_cast<std::size_t>(want);
    f->tensors_.push_back(std::move(t));
  }
  // The format requires the tensors to tile the data buffer exactly: no overlaps, no holes.
  std::vector<std::size_t> order(f->tensors_.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto off = [&](std::size_t i) { return static_cast<const unsigned char*>(f->tensors_[i].data) - data; };
  // By (begin, size): an empty tensor sharing its begin with another must not look like an overlap.
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return off(a) != off(b) ? off(a) < off(b) : f->tensors_[a].bytes < f->tensors_[b].bytes;
  });
  std::ptrdiff_t cursor = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const TensorView& t = f->tensors_[order[k]];
    if (off(order[k]) < cursor) {
      *error = path + ": tensor '" + t.name + "' overlaps tensor '" + f->tensors_[order[k - 1]].name + "'";
      return nullptr;
    }
    if (off(order[k]) > cursor) {
      *error = path + ": " + std::to_string(off(order[k]) - cursor) + " unindexed bytes before tensor '" + t.name +
               "' (the format forbids holes in the data)";
      return nullptr;
    }
    cursor = off(order[k]) + static_cast<std::ptrdiff_t>(t.bytes);
  }
  if (static_cast<std::uint64_t>(cursor) != data_bytes) {
    *error = path + ": " + std::to_string(data_bytes - static_cast<std::uint64_t>(cursor)) +
             " trailing bytes after the last tensor (oversized or corrupt file)";
    return nullptr;
  }
  for (std::size_t i = 0; i < f->tensors_.size(); ++i) {
    f->index_.emplace(f->tensors_[i].name, i);  // names are unique: core::parse_json refuses repeated keys
  }
  return f;
}

SafetensorsFile::~SafetensorsFile() {
  if (map_ != nullptr) ::munmap(map_, map_bytes_);
}

const TensorView* SafetensorsFile::find(const std::string& name) const {
  const auto it = index_.find(name);
  return it == index_.end() ? nullptr : &tensors_[it->second];
}

std::unique_ptr<Checkpoint> Checkpoint::open(const std::string& path, std::string* error) {
  auto ck = std::make_unique<Checkpoint>();
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    *error = path + ": " + std::strerror(errno);
    return nullptr;
  }
  std::string index_path;
  std::vector<std::string> shard_paths;
  if (S_ISDIR(st.st_mode)) {
    const std::string idx = path + "/model.safetensors.index.json";
    const std::string single = path + "/model.safetensors";
    if (::stat(idx.c_str(), &st) == 0) {
      index_path = idx;
    } else if (::stat(single.c_str(), &st) == 0) {
      shard_paths.push_back(single);
    } else {
      *error = path + ": neither model.safetensors.index.json nor model.safetensors in this folder";
      return nullptr;
    }
  } else if (path.size() > 5 && path.compare(path.size() - 5, 5, ".json") == 0) {
    index_path = path;
  } else {
    shard_paths.push_back(path);
  }
  std::map<std::string, std::string> weight_map;  // tensor → shard file name
  std::string dir;
  if (!index_path.empty()) {
    const std::size_t slash = index_path.find_last_of('/');
    dir = slash == std::string::npos ? "" : index_path.substr(0, slash + 1);
    core::Json root;
    if (const Status parsed = core::read_json_file(index_path, &root); !parsed.is_ok()) {
      *error = parsed.message();
      return nullptr;
    }
    if (!root.is_object() || !root.contains("weight_map") || !root["weight_map"].is_object()) {
      *error = index_path + ": expected an object with a \"weight_map\" object";
      return nullptr;
    }
    for (const auto& [name, value] : root["weight_map"].items()) {
      if (!value.is_string()) {
        *error = index_path + ": shard of tensor '" + name + "' is not a string";
        return nullptr;
      }
      const std::string shard = value.get<std::string>();
      // Shards live beside the index: no paths, so an index cannot point the loader elsewhere.
      if (shard.empty() || shard.find('/') != std::string::npos || shard[0] == '.') {
        *error = index_path + ": shard '" + shard + "' of tensor '" + name + "' is not a plain file name";
        return nullptr;
      }
      weight_map.emplace(name, shard);  // a repeated name is refused by the reader
      if (std::find(shard_paths.begin(), shard_paths.end(), dir + shard) == shard_paths.end()) {
        shard_paths.push_back(dir + shard);
      }
    }
  }
  for (const std::string& sp : shard_paths) {
    auto shard = SafetensorsFile::open(sp, error);
    if (!shard) return nullptr;
    for (const TensorView& t : shard->tensors()) {
      if (ck->by_name_.count(t.name) != 0) {
        *error = sp + ": tensor '" + t.name + "' also appears in another shard";
        return nullptr;
      }
      ck->by_name_[t.name] = &t;
    }
    ck->shards_.push_back(std::move(shard));
  }
  for (const auto& [name, shard] : weight_map) {
    const SafetensorsFile* holder = nullptr;
    for (const auto& sh : ck->shards_) {
      if (sh->path() == dir + shard) holder = sh.get();
    }
    if (holder == nullptr || holder->find(name) == nullptr) {
      *error = index_path + ": weight_map names tensor '" + name + "' in " + shard + ", which does not hold it";
      return nullptr;
    }
  }
  return ck;
}

const TensorView* Checkpoint::find(const std::string& name) const {
  const auto it = by_name_.find(name);
  return it == by_name_.end() ? nullptr : it->second;
}

std::vector<const TensorView*> Checkpoint::tensors() const {
  std::vector<const TensorView*> out;
  for (const auto& s : shards_) {
    for (const auto& t : s->tensors()) out.push_back(&t);
  }
  return out;
}

std::string write_safetensors(const std::string& path, const std::vector<TensorToWrite>& tensors,
                              const std::map<std::string, std::string>& metadata) {
  std::vector<const TensorToWrite*> order;
  order.reserve(tensors.size());
  for (const auto& t : tensors) order.push_back(&t);
  std::stable_sort(order.begin(), order.end(), [](const TensorToWrite* a, const TensorToWrite* b) {
    return dtype_bytes(a->dtype) > dtype_bytes(b->dtype);
  });
  std::ostringstream h;
  h << "{";
  bool first = true;
  if (!metadata.empty()) {
    h << "\"__metadata__\":{";
    bool mfirst = true;
    for (const auto& [k, v] : metadata) {
      h << (mfirst ? "" : ",") << core::json_quote(k) << ":" << core::json_quote(v);
      mfirst = false;
    }
    h << "}";
    first = false;
  }
  std::uint64_t offset = 0;
  for (const TensorToWrite* t : order) {
    std::uint64_t numel = 1;
    for (std::int64_t d : t->shape) {
      if (d < 0) return path + ": tensor '" + t->name + "' has a negative dimension";
      numel *= static_cast<std::uint64_t>(d);
    }
    const std::uint64_t bytes = numel * dtype_bytes(t->dtype);
    h << (first ? "" : ",") << core::json_quote(t->name) << ":{\"dtype\":\"" << dtype_name(t->dtype)
      << "\",\"shape\":[";
    for (std::size_t i = 0; i < t->shape.size(); ++i) h << (i ? "," : "") << t->shape[i];
    h << "],\"data_offsets\":[" << offset << "," << offset + bytes << "]}";
    offset += bytes;
    first = false;
  }
  h << "}";
  std::string header = h.str();
  while ((8 + header.size()) % 8 != 0) header += ' ';  // data starts 8-byte aligned
  // Durable: a crash or power cut mid-write leaves the old model, never a truncated one.
  core::DurableFile out;
  if (const Status st = out.open(path); !st.is_ok()) return st.message();
  unsigned char len[8];
  std::uint64_t n = header.size();
  for (int i = 0; i < 8; ++i) len[i] = static_cast<unsigned char>(n >> (8 * i));
  if (const Status st = out.write(len, 8); !st.is_ok()) return st.message();
  if (const Status st = out.write(header.data(), header.size()); !st.is_ok()) return st.message();
  for (const TensorToWrite* t : order) {
    std::uint64_t numel = 1;
    for (std::int64_t d : t->shape) numel *= static_cast<std::uint64_t>(d);
    if (const Status st = out.write(t->data, numel * dtype_bytes(t->dtype)); !st.is_ok()) return st.message();
  }
  if (const Status st = out.commit(); !st.is_ok()) return st.message();
  return "";
}

}  // namespace pointact::models
