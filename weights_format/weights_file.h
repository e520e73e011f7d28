// Reader of the .exot weights format (FORMAT.md beside this file): reads the file into a
// private buffer and validates all of it before handing out a single pointer; the file itself
// is not used after the constructor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace exot {

// Every problem with a weights file: the message is "FILE: what is wrong", one line.
class WeightsError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

enum class DType : uint32_t { F32 = 0, I64 = 1, BF16 = 2 };
const char* dtype_name(DType t);
size_t dtype_size(DType t);

struct TensorInfo {
    std::string name;
    DType dtype = DType::F32;
    std::vector<int64_t> shape;  // empty = scalar
    uint64_t offset = 0;         // from the start of the data section
    uint64_t nbytes = 0;
    uint32_t crc32 = 0;
    const void* data = nullptr;  // into the file's private copy, 64-byte aligned

    int64_t numel() const;
    const float* f32() const { return static_cast<const float*>(data); }
};

// Ordered key -> value strings with typed accessors that throw WeightsError naming the file.
class WeightsConfig {
public:
    void set(const std::string& key, const std::string& value);
    bool has(const std::string& key) const;
    const std::string& str(const std::string& key) const;
    int64_t i64(const std::string& key) const;
    double f64(const std::string& key) const;
    std::vector<double> f64_list(const std::string& key) const;
    std::vector<int64_t> i64_list(const std::string& key) const;
    const std::vector<std::pair<std::string, std::string>>& items() const { return items_; }
    std::string source;  // the file name, for messages

private:
    [[noreturn]] void fail(const std::string& key, const std::string& what) const;
    std::vector<std::pair<std::string, std::string>> items_;
    std::map<std::string, size_t> index_;
};

struct WeightsVerifyOptions {
    bool checksums = true;   // CRC-32 of every tensor
    bool finite = true;      // no NaN/Inf in float tensors
};

class WeightsFile {
public:
    // Reads `path` into memory and fully validates it; throws WeightsError on any problem (also
    // a file that is not regular, or that changes size while it is read).
    explicit WeightsFile(const std::string& path, const WeightsVerifyOptions& opt = {});
    // Validates a private, 64-byte aligned copy of `size` bytes already in memory (a file
    // read by other means, a fuzzer's input); `name` stands for the file in messages.
    WeightsFile(const void* bytes, size_t size, const std::string& name, const WeightsVerifyOptions& opt = {});
    ~WeightsFile();
    WeightsFile(const WeightsFile&) = delete;
    WeightsFile& operator=(const WeightsFile&) = delete;

    const std::string& path() const { return path_; }
    uint32_t version() const { return version_; }
    uint64_t file_size() const { return size_; }
    const WeightsConfig& config() const { return config_; }
    const std::vector<TensorInfo>& tensors() const { return tensors_; }
    // nullptr if absent.
    const TensorInfo* find(const std::string& name) const;
    // Throws WeightsError "FILE: tensor NAME missing" if absent.
    const TensorInfo& get(const std::string& name) const;

    [[noreturn]] void fail(const std::string& what) const;

private:
    void validate(const WeightsVerifyOptions& opt);
    void release();

    std::string path_;
    const uint8_t* map_ = nullptr;  // the file's bytes: a 64-byte aligned heap buffer we own
    uint64_t size_ = 0;
    uint32_t version_ = 0;
    WeightsConfig config_;
    std::vector<TensorInfo> tensors_;
    std::map<std::string, size_t> by_name_;
};

// CRC-32 with the zlib polynomial (what Python's zlib.crc32 computes).
uint32_t crc32(const void* data, size_t n, uint32_t crc = 0);

// Parses config text ("key = value" lines); throws WeightsError mentioning `source`.
WeightsConfig parse_config(const std::string& text, const std::string& source);

}  // namespace exot
