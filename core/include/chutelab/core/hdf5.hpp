#pragma once
// A small RAII layer over the HDF5 C++ API: named datasets of numeric arrays with `unit` and
// `description` attributes, scalar attributes on any object, and the common file attributes
// (docs/formats.md). Writers write NAME.tmp and rename on commit(); readers check shape and
// type and report a mismatch as a UserError naming file and dataset.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace chutelab {

struct DatasetInfo {
  std::string unit;         // SI unit ("m", "m/s", "px", "1" for dimensionless, "" for ids)
  std::string description;  // one line a person reads in `chutelab info` or h5dump
};

using AttributeValue = std::variant<std::string, double, std::int64_t>;

// Shape used when reading: kAnyExtent accepts any extent along that axis.
inline constexpr std::int64_t kAnyExtent = -1;

class H5Writer {
 public:
  // Creates final_path + ".tmp"; nothing appears under final_path until commit().
  explicit H5Writer(std::filesystem::path final_path);
  ~H5Writer();  // without commit(): closes and deletes the temporary file
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  // Writes a dataset of the given shape (row-major); intermediate groups are created.
  // T is one of float, double, int32_t, int64_t, uint8_t, uint16_t, uint32_t.
  template <class T>
  void write(const std::string& name, std::span<const T> data,
             const std::vector<std::size_t>& shape, const DatasetInfo& info);
  template <class T>
  void write(const std::string& name, const std::vector<T>& data,
             const std::vector<std::size_t>& shape, const DatasetInfo& info) {
    write<T>(name, std::span<const T>(data), shape, info);
  }

  void create_group(const std::string& name);
  // object is "/" for the file, or a group or dataset path.
  void set_attribute(const std::string& object, const std::string& key,
                     const AttributeValue& value);

  // The common file attributes: chutelab_version, git_hash, command_line, created_utc, and
  // `parameters` (the case file or option set that produced the file, as text).
  void write_provenance(const std::string& parameters);

  // Closes the file and renames it into place: finish() then publish(). A command with several
  // outputs finishes them all before it publishes any (DESIGN.md "Errors").
  void commit();
  // Closes the file; a write error (a full disk) is a UserError naming the file, and the
  // temporary file stays until the destructor removes it.
  void finish();
  // Renames the finished file into place.
  void publish();
  // Opens the finished, unpublished file again for more datasets (results computed by reading
  // it back); finish() closes it again.
  void reopen();
  // Where the file is until publish().
  const std::filesystem::path& unpublished_path() const { return tmp_path_; }
  const std::filesystem::path& path() const { return final_path_; }

 private:
  struct Impl;
  std::filesystem::path final_path_;
  std::filesystem::path tmp_path_;
  std::unique_ptr<Impl> impl_;
  bool committed_ = false;
};

// "000042": the six-digit number of numbered groups (snapshots/NNNNNN, views/NNNNNN) and of
// numbered image files (docs/formats.md).
std::string six_digits(std::size_t k);

// Whether the file starts with an HDF5 signature.
bool is_hdf5_file(const std::filesystem::path& path);

// Files are written in the HDF5 1.10 format, whose metadata is checksummed; strings are
// fixed-length. The reader refuses what it cannot read safely: variable-length strings, and
// datasets whose shape would not fit in the file.
class H5Reader {
 public:
  // A missing file or one that is not HDF5 is a UserError naming it.
  explicit H5Reader(std::filesystem::path path);
  ~H5Reader();
  H5Reader(const H5Reader&) = delete;
  H5Reader& operator=(const H5Reader&) = delete;

  bool exists(const std::string& name) const;
  std::vector<std::size_t> shape(const std::string& name) const;

  // Reads a dataset whose element type must be T exactly (no silent narrowing) and whose shape
  // matches expected_shape (kAnyExtent per free axis; empty: any shape).
  template <class T>
  std::vector<T> read(const std::string& name,
                      const std::vector<std::int64_t>& expected_shape = {}) const;

  DatasetInfo info(const std::string& name) const;
  bool has_attribute(const std::string& object, const std::string& key) const;
  AttributeValue attribute(const std::string& object, const std::string& key) const;
  std::string attribute_string(const std::string& object, const std::string& key) const;
  double attribute_double(const std::string& object, const std::string& key) const;
  std::int64_t attribute_int(const std::string& object, const std::string& key) const;

  // Names of the members of a group, in creation-independent (alphabetical) order.
  std::vector<std::string> members(const std::string& group) const;

  // A human-readable listing of every group, dataset (shape, type, unit) and attribute.
  std::string describe() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  struct Impl;
  std::filesystem::path path_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace chutelab
