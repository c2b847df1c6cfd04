// The HDF5 layer on the C API. The C++ API's H5File closes again in its destructor after a
// failed close, which crashes HDF5 1.10 on a full disk; here every handle is closed exactly once
// and every failure becomes a UserError naming the file, with HDF5's own message (the OS error
// where there is one) inside it. HDF5's automatic error printing is off.
#include "chutelab/core/hdf5.hpp"

#include <cstdio>

#include <hdf5.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <optional>
#include <sstream>
#include <system_error>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/core/version.hpp"

namespace chutelab {
namespace {

// An attribute larger than this is refused before it is read: ours are at most a case file.
constexpr hsize_t kMaxAttributeBytes = 16u << 20;

void silence_hdf5() {
  static const bool once = [] {
    // A file whose close failed (a full disk) stays open inside HDF5, and closing it again at
    // exit crashes HDF5 1.10: the library's own exit-time clean-up is left out. The process
    // ends anyway; the operating system closes the file.
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
}

// What went wrong in the last failed HDF5 call: the OS error where the file driver reports one
// ("No space left on device" as "disk full"), else the innermost description.
std::string hdf5_error_text() {
  std::vector<std::string> lines;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
        if (e->desc) static_cast<std::vector<std::string>*>(data)->push_back(e->desc);
        return 0;
      },
      &lines);
  H5Eclear2(H5E_DEFAULT);
  for (const std::string& line : lines) {
    const auto errno_at = line.find("errno = ");
    if (errno_at != std::string::npos) return os_error_text(std::atoi(line.c_str() + errno_at + 8));
    const std::string key = "error message = '";
    const auto at = line.find(key);
    if (at != std::string::npos) {
      const auto end = line.find('\'', at + key.size());
      return line.substr(at + key.size(), end - at - key.size());
    }
  }
  return lines.empty() ? "HDF5 error" : lines.front();
}

// One HDF5 identifier, closed once by its own close function.
class Id {
 public:
  Id() = default;
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Id& operator=(Id&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

template <class T>
hid_t native_type();
template <>
hid_t native_type<float>() {
  return H5T_NATIVE_FLOAT;
}
template <>
hid_t native_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
hid_t native_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
hid_t native_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
hid_t native_type<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}
template <>
hid_t native_type<std::uint16_t>() {
  return H5T_NATIVE_UINT16;
}
template <>
hid_t native_type<std::uint32_t>() {
  return H5T_NATIVE_UINT32;
}

template <class T>
constexpr const char* type_name() {
  if constexpr (std::is_same_v<T, float>) return "float32";
  if constexpr (std::is_same_v<T, double>) return "float64";
  if constexpr (std::is_same_v<T, std::int32_t>) return "int32";
  if constexpr (std::is_same_v<T, std::int64_t>) return "int64";
  if constexpr (std::is_same_v<T, std::uint8_t>) return "uint8";
  if constexpr (std::is_same_v<T, std::uint16_t>) return "uint16";
  if constexpr (std::is_same_v<T, std::uint32_t>) return "uint32";
  return "?";
}

std::string stored_type_name(hid_t dataset) {
  const Id type(H5Dget_type(dataset), H5Tclose);
  if (!type.valid()) return "other";
  const H5T_class_t cls = H5Tget_class(type.get());
  const std::size_t bits = H5Tget_size(type.get()) * 8;
  if (cls == H5T_FLOAT) return "float" + std::to_string(bits);
  if (cls == H5T_INTEGER) {
    return (H5Tget_sign(type.get()) != H5T_SGN_NONE ? "int" : "uint") + std::to_string(bits);
  }
  if (cls == H5T_STRING) return "string";
  return "other";
}

std::string shape_string(const std::vector<std::size_t>& shape) {
  std::string s = "(";
  for (std::size_t k = 0; k < shape.size(); ++k) {
    if (k) s += ", ";
    s += std::to_string(shape[k]);
  }
  return s + ")";
}

bool link_exists(hid_t file, const std::string& path) {
  if (path.empty() || path == "/") return true;
  // Every prefix must exist for H5Lexists to answer without error.
  std::size_t pos = 0;
  while (true) {
    pos = path.find('/', pos + 1);
    const std::string prefix = path.substr(0, pos);
    if (!prefix.empty() && prefix != "/" && H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    if (pos == std::string::npos) return true;
  }
}

Id open_object(hid_t file, const std::string& path) {
  return {H5Oopen(file, path.empty() ? "/" : path.c_str(), H5P_DEFAULT), H5Oclose};
}

bool is_dataset(hid_t file, const std::string& path) {
  const Id o = open_object(file, path);
  return o.valid() && H5Iget_type(o.get()) == H5I_DATASET;
}

// Reads a scalar attribute; strings only if fixed-length and of a sane size. A variable-length
// string is refused: reading one from a damaged file can crash inside HDF5's heap code.
std::optional<AttributeValue> read_attribute(hid_t attr, std::string& why) {
  const Id type(H5Aget_type(attr), H5Tclose);
  const Id space(H5Aget_space(attr), H5Sclose);
  if (!type.valid() || !space.valid()) {
    why = hdf5_error_text();
    return std::nullopt;
  }
  if (H5Sget_simple_extent_npoints(space.get()) != 1) {
    why = "not a scalar";
    return std::nullopt;
  }
  switch (H5Tget_class(type.get())) {
    case H5T_STRING: {
      if (H5Tis_variable_str(type.get()) != 0) {
        why = "a variable-length string (not read; chutelab writes fixed-length strings)";
        return std::nullopt;
      }
      const std::size_t size = H5Tget_size(type.get());
      if (size == 0 || size > kMaxAttributeBytes || H5Aget_storage_size(attr) < size) {
        why = "a string of implausible size " + std::to_string(size);
        return std::nullopt;
      }
      const Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mem.get(), size);
      std::string s(size, '\0');
      if (H5Aread(attr, mem.get(), s.data()) < 0) {
        why = hdf5_error_text();
        return std::nullopt;
      }
      s.resize(std::strlen(s.c_str()));
      return s;
    }
    case H5T_FLOAT: {
      double d = 0;
      if (H5Aread(attr, H5T_NATIVE_DOUBLE, &d) < 0) break;
      return d;
    }
    case H5T_INTEGER: {
      std::int64_t i = 0;
      if (H5Aread(attr, H5T_NATIVE_INT64, &i) < 0) break;
      return i;
    }
    default:
      why = "of an unsupported type";
      return std::nullopt;
  }
  why = hdf5_error_text();
  return std::nullopt;
}

std::string attribute_text(const AttributeValue& v) {
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  std::ostringstream os;
  std::visit([&os](const auto& x) { os << x; }, v);
  return os.str();
}

std::vector<std::string> attribute_names(hid_t object) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  H5Aiterate2(
      object, H5_INDEX_NAME, H5_ITER_INC, &idx,
      [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &names);
  return names;
}

}  // namespace

// ---------------------------------------------------------------------------------------- writer

struct H5Writer::Impl {
  hid_t file = H5I_INVALID_HID;  // closed once, by finish() or the destructor
  [[noreturn]] void fail(const std::string& what, const std::filesystem::path& final_path) const {
    throw UserError(what + ": " + hdf5_error_text(), final_path.string());
  }
};

H5Writer::H5Writer(std::filesystem::path final_path)
    : final_path_(std::move(final_path)), tmp_path_(temporary_path(final_path_)), impl_(new Impl) {
  silence_hdf5();
  // The 1.10 file format checksums all metadata, so a damaged file is refused when read.
  const Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_V110);
  impl_->file = H5Fcreate(tmp_path_.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (impl_->file < 0) {
    const std::string why = hdf5_error_text();
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);
    throw UserError("cannot create HDF5 file: " + why, final_path_.string());
  }
}

H5Writer::~H5Writer() {
  if (committed_) return;
  if (impl_ && impl_->file >= 0) {
    H5Fclose(impl_->file);  // once, whatever it returns: a second close crashes HDF5
    H5Eclear2(H5E_DEFAULT);
  }
  std::error_code ec;
  std::filesystem::remove(tmp_path_, ec);
}

namespace {

void ensure_parent_groups(hid_t file, const std::string& path) {
  std::size_t pos = 0;
  while ((pos = path.find('/', pos + 1)) != std::string::npos) {
    const std::string prefix = path.substr(0, pos);
    if (!link_exists(file, prefix)) {
      const Id g(H5Gcreate2(file, prefix.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!g.valid()) throw std::runtime_error("group");
    }
  }
}

// Strings are fixed-length and null-terminated (docs/formats.md).
bool write_attribute(hid_t object, const std::string& key, const AttributeValue& value) {
  if (H5Aexists(object, key.c_str()) > 0 && H5Adelete(object, key.c_str()) < 0) return false;
  const Id scalar(H5Screate(H5S_SCALAR), H5Sclose);
  if (const auto* s = std::get_if<std::string>(&value)) {
    const Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), s->size() + 1);
    H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
    const Id a(H5Acreate2(object, key.c_str(), type.get(), scalar.get(), H5P_DEFAULT, H5P_DEFAULT),
               H5Aclose);
    return a.valid() && H5Awrite(a.get(), type.get(), s->c_str()) >= 0;
  }
  const bool is_double = std::holds_alternative<double>(value);
  const hid_t type = is_double ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
  const Id a(H5Acreate2(object, key.c_str(), type, scalar.get(), H5P_DEFAULT, H5P_DEFAULT),
             H5Aclose);
  const void* data = is_double ? static_cast<const void*>(&std::get<double>(value))
                               : static_cast<const void*>(&std::get<std::int64_t>(value));
  return a.valid() && H5Awrite(a.get(), type, data) >= 0;
}

}  // namespace

template <class T>
void H5Writer::write(const std::string& name, std::span<const T> data,
                     const std::vector<std::size_t>& shape, const DatasetInfo& info) {
  std::size_t count = 1;
  for (auto n : shape) count *= n;
  CHUTELAB_ASSERT(count == data.size());
  CHUTELAB_ASSERT(!committed_ && impl_->file >= 0);
  const hid_t file = impl_->file;
  try {
    ensure_parent_groups(file, name);
  } catch (const std::runtime_error&) {
    impl_->fail("cannot create the groups of '" + name + "'", final_path_);
  }
  const std::vector<hsize_t> dims(shape.begin(), shape.end());
  const Id space(dims.empty()
                     ? H5Screate(H5S_SCALAR)
                     : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                 H5Sclose);
  // Data are checksummed (Fletcher-32, in chunks of at most 4 MiB), as the metadata are by the
  // file format: a damaged byte anywhere is refused when read.
  const Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (count > 0 && !dims.empty()) {
    std::vector<hsize_t> chunk = dims;
    std::size_t row = sizeof(T);
    for (std::size_t k = 1; k < chunk.size(); ++k) row *= chunk[k];
    chunk[0] = std::clamp<hsize_t>((4u << 20) / std::max<std::size_t>(row, 1), 1, chunk[0]);
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_fletcher32(dcpl.get());
  }
  const Id ds(H5Dcreate2(file, name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT, dcpl.get(),
                         H5P_DEFAULT),
              H5Dclose);
  if (!ds.valid()) impl_->fail("cannot create dataset '" + name + "'", final_path_);
  if (count > 0 &&
      H5Dwrite(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0) {
    impl_->fail("cannot write dataset '" + name + "'", final_path_);
  }
  if (!write_attribute(ds.get(), "unit", info.unit) ||
      !write_attribute(ds.get(), "description", info.description)) {
    impl_->fail("cannot write the attributes of '" + name + "'", final_path_);
  }
}

void H5Writer::create_group(const std::string& name) {
  try {
    ensure_parent_groups(impl_->file, name + "/");
  } catch (const std::runtime_error&) {
    impl_->fail("cannot create group '" + name + "'", final_path_);
  }
}

void H5Writer::set_attribute(const std::string& object, const std::string& key,
                             const AttributeValue& value) {
  const Id o = open_object(impl_->file, object);
  if (!o.valid() || !write_attribute(o.get(), key, value)) {
    impl_->fail("cannot write attribute '" + key + "' of '" + object + "'", final_path_);
  }
}

void H5Writer::write_provenance(const std::string& parameters) {
  set_attribute("/", "chutelab_version", std::string(version_string()));
  set_attribute("/", "git_hash", std::string(git_hash()));
  set_attribute("/", "command_line", run_context().command_line);
  set_attribute("/", "created_utc", utc_timestamp());
  set_attribute("/", "parameters", parameters);
}

void H5Writer::finish() {
  CHUTELAB_ASSERT(!committed_);
  if (impl_->file < 0) return;
  const hid_t file = impl_->file;
  impl_->file = H5I_INVALID_HID;  // closed once, even when closing fails
  if (H5Fclose(file) < 0) impl_->fail("cannot write HDF5 file", final_path_);
}

void H5Writer::reopen() {
  CHUTELAB_ASSERT(!committed_ && impl_->file < 0);
  const Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_V110);
  impl_->file = H5Fopen(tmp_path_.string().c_str(), H5F_ACC_RDWR, fapl.get());
  if (impl_->file < 0) impl_->fail("cannot reopen HDF5 file", final_path_);
}

void H5Writer::publish() {
  CHUTELAB_ASSERT(!committed_ && impl_->file < 0);
  rename_into_place(tmp_path_, final_path_);
  committed_ = true;
}

void H5Writer::commit() {
  finish();
  publish();
}

template void H5Writer::write<float>(const std::string&, std::span<const float>,
                                     const std::vector<std::size_t>&, const DatasetInfo&);
template void H5Writer::write<double>(const std::string&, std::span<const double>,
                                      const std::vector<std::size_t>&, const DatasetInfo&);
template void H5Writer::write<std::int32_t>(const std::string&, std::span<const std::int32_t>,
                                            const std::vector<std::size_t>&, const DatasetInfo&);
template void H5Writer::write<std::int64_t>(const std::string&, std::span<const std::int64_t>,
                                            const std::vector<std::size_t>&, const DatasetInfo&);
template void H5Writer::write<std::uint8_t>(const std::string&, std::span<const std::uint8_t>,
                                            const std::vector<std::size_t>&, const DatasetInfo&);
template void H5Writer::write<std::uint16_t>(const std::string&, std::span<const std::uint16_t>,
                                             const std::vector<std::size_t>&, const DatasetInfo&);
template void H5Writer::write<std::uint32_t>(const std::string&, std::span<const std::uint32_t>,
                                             const std::vector<std::size_t>&, const DatasetInfo&);

// ---------------------------------------------------------------------------------------- reader

struct H5Reader::Impl {
  hid_t file = H5I_INVALID_HID;
  std::uintmax_t file_bytes = 0;
  ~Impl() {
    if (file >= 0) H5Fclose(file);
  }
};

bool is_hdf5_file(const std::filesystem::path& path) {
  silence_hdf5();
  const htri_t r = H5Fis_hdf5(path.string().c_str());
  H5Eclear2(H5E_DEFAULT);
  return r > 0;
}

H5Reader::H5Reader(std::filesystem::path path) : path_(std::move(path)), impl_(new Impl) {
  silence_hdf5();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path_, ec)) throw UserError("no such file", path_.string());
  impl_->file_bytes = std::filesystem::file_size(path_, ec);
  if (!is_hdf5_file(path_)) throw UserError("not an HDF5 file", path_.string());
  impl_->file = H5Fopen(path_.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (impl_->file < 0) {
    throw UserError("cannot open HDF5 file (damaged?): " + hdf5_error_text(), path_.string());
  }
}

H5Reader::~H5Reader() = default;

bool H5Reader::exists(const std::string& name) const {
  return link_exists(impl_->file, name);
}

std::vector<std::size_t> H5Reader::shape(const std::string& name) const {
  if (!exists(name) || !is_dataset(impl_->file, name)) {
    throw UserError("missing dataset '" + name + "'", path_.string());
  }
  const Id ds(H5Dopen2(impl_->file, name.c_str(), H5P_DEFAULT), H5Dclose);
  const Id space(ds.valid() ? H5Dget_space(ds.get()) : H5I_INVALID_HID, H5Sclose);
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 0 || rank > 32) {
    throw UserError("'" + name + "' is not a readable dataset: " + hdf5_error_text(),
                    path_.string());
  }
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return {dims.begin(), dims.end()};
}

template <class T>
std::vector<T> H5Reader::read(const std::string& name,
                              const std::vector<std::int64_t>& expected_shape) const {
  const std::vector<std::size_t> dims = shape(name);
  const Id ds(H5Dopen2(impl_->file, name.c_str(), H5P_DEFAULT), H5Dclose);
  const std::string stored = stored_type_name(ds.get());
  if (stored != type_name<T>()) {
    throw UserError("dataset '" + name + "' has type " + stored + ", expected " + type_name<T>(),
                    path_.string());
  }
  if (!expected_shape.empty()) {
    bool ok = expected_shape.size() == dims.size();
    for (std::size_t k = 0; ok && k < dims.size(); ++k) {
      ok =
          expected_shape[k] == kAnyExtent || static_cast<std::size_t>(expected_shape[k]) == dims[k];
    }
    if (!ok) {
      std::string want = "(";
      for (std::size_t k = 0; k < expected_shape.size(); ++k) {
        if (k) want += ", ";
        want += expected_shape[k] == kAnyExtent ? "any" : std::to_string(expected_shape[k]);
      }
      throw UserError(
          "dataset '" + name + "' has shape " + shape_string(dims) + ", expected " + want + ")",
          path_.string());
    }
  }
  // The data must fit in the file (we write uncompressed; checksums add to the storage): a
  // damaged shape is refused before anything is allocated for it.
  long double bytes = sizeof(T);
  for (auto n : dims) bytes *= static_cast<long double>(n);
  if (bytes > static_cast<long double>(impl_->file_bytes) ||
      static_cast<long double>(H5Dget_storage_size(ds.get())) < bytes) {
    throw UserError("dataset '" + name + "' of shape " + shape_string(dims) +
                        " does not fit in the file (damaged or compressed)",
                    path_.string());
  }
  std::vector<T> out(static_cast<std::size_t>(bytes) / sizeof(T));
  if (!out.empty() &&
      H5Dread(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
    throw UserError("cannot read dataset '" + name + "': " + hdf5_error_text(), path_.string());
  }
  return out;
}

template std::vector<float> H5Reader::read<float>(const std::string&,
                                                  const std::vector<std::int64_t>&) const;
template std::vector<double> H5Reader::read<double>(const std::string&,
                                                    const std::vector<std::int64_t>&) const;
template std::vector<std::int32_t> H5Reader::read<std::int32_t>(
    const std::string&, const std::vector<std::int64_t>&) const;
template std::vector<std::int64_t> H5Reader::read<std::int64_t>(
    const std::string&, const std::vector<std::int64_t>&) const;
template std::vector<std::uint8_t> H5Reader::read<std::uint8_t>(
    const std::string&, const std::vector<std::int64_t>&) const;
template std::vector<std::uint16_t> H5Reader::read<std::uint16_t>(
    const std::string&, const std::vector<std::int64_t>&) const;
template std::vector<std::uint32_t> H5Reader::read<std::uint32_t>(
    const std::string&, const std::vector<std::int64_t>&) const;

DatasetInfo H5Reader::info(const std::string& name) const {
  DatasetInfo info;
  if (has_attribute(name, "unit")) info.unit = attribute_string(name, "unit");
  if (has_attribute(name, "description")) info.description = attribute_string(name, "description");
  return info;
}

bool H5Reader::has_attribute(const std::string& object, const std::string& key) const {
  if (!exists(object)) return false;
  const Id o = open_object(impl_->file, object);
  const bool has = o.valid() && H5Aexists(o.get(), key.c_str()) > 0;
  H5Eclear2(H5E_DEFAULT);
  return has;
}

AttributeValue H5Reader::attribute(const std::string& object, const std::string& key) const {
  if (!has_attribute(object, key)) {
    throw UserError("missing attribute '" + key + "' of '" + object + "'", path_.string());
  }
  const Id o = open_object(impl_->file, object);
  const Id a(H5Aopen(o.get(), key.c_str(), H5P_DEFAULT), H5Aclose);
  std::string why = "cannot be opened";
  const auto v = a.valid() ? read_attribute(a.get(), why) : std::nullopt;
  if (!v) {
    throw UserError("attribute '" + key + "' of '" + object + "' is " + why, path_.string());
  }
  return *v;
}

std::string H5Reader::attribute_string(const std::string& object, const std::string& key) const {
  const AttributeValue v = attribute(object, key);
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  throw UserError("attribute '" + key + "' of '" + object + "' is not a string", path_.string());
}

double H5Reader::attribute_double(const std::string& object, const std::string& key) const {
  const AttributeValue v = attribute(object, key);
  if (const auto* d = std::get_if<double>(&v)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  throw UserError("attribute '" + key + "' of '" + object + "' is not a number", path_.string());
}

std::int64_t H5Reader::attribute_int(const std::string& object, const std::string& key) const {
  const AttributeValue v = attribute(object, key);
  if (const auto* i = std::get_if<std::int64_t>(&v)) return *i;
  throw UserError("attribute '" + key + "' of '" + object + "' is not an integer", path_.string());
}

std::vector<std::string> H5Reader::members(const std::string& group) const {
  const std::string g = group.empty() ? "/" : group;
  const Id o = open_object(impl_->file, g);
  H5G_info_t info{};
  if (!o.valid() || H5Iget_type(o.get()) != H5I_GROUP || H5Gget_info(o.get(), &info) < 0) {
    H5Eclear2(H5E_DEFAULT);
    throw UserError("missing group '" + g + "'", path_.string());
  }
  std::vector<std::string> names;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    const ssize_t n =
        H5Lget_name_by_idx(o.get(), ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    if (n < 0 || n > 4096) {
      throw UserError("group '" + g + "' is damaged: " + hdf5_error_text(), path_.string());
    }
    std::string name(static_cast<std::size_t>(n) + 1, '\0');
    H5Lget_name_by_idx(o.get(), ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size(),
                       H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(n));
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string H5Reader::describe() const {
  std::ostringstream os;
  const auto list_attributes = [&](const std::string& path, const std::string& indent) {
    const Id o = open_object(impl_->file, path);
    if (!o.valid()) throw UserError("cannot open '" + path + "'", path_.string());
    for (const std::string& key : attribute_names(o.get())) {
      const Id a(H5Aopen(o.get(), key.c_str(), H5P_DEFAULT), H5Aclose);
      std::string why = "cannot be opened";
      const auto v = a.valid() ? read_attribute(a.get(), why) : std::nullopt;
      std::string text = v ? attribute_text(*v) : "<" + why + ">";
      if (text.size() > 200) text = text.substr(0, 200) + "...";
      std::replace(text.begin(), text.end(), '\n', ' ');
      os << indent << "@" << key << " = " << text << "\n";
    }
  };
  const auto walk = [&](const auto& self, const std::string& group, const std::string& indent,
                        int depth) -> void {
    if (depth > 64) throw UserError("groups nested deeper than 64 (damaged?)", path_.string());
    for (const auto& name : members(group)) {
      const std::string path = (group == "/" ? "" : group) + "/" + name;
      if (is_dataset(impl_->file, path)) {
        const Id ds(H5Dopen2(impl_->file, path.c_str(), H5P_DEFAULT), H5Dclose);
        const DatasetInfo di = info(path);
        os << indent << name << "  " << stored_type_name(ds.get()) << " "
           << shape_string(shape(path));
        if (!di.unit.empty()) os << " [" << di.unit << "]";
        if (!di.description.empty()) os << "  " << di.description;
        os << "\n";
      } else {
        os << indent << name << "/\n";
        list_attributes(path, indent + "  ");
        self(self, path, indent + "  ", depth + 1);
      }
    }
  };
  os << path_.string() << "\n";
  list_attributes("/", "  ");
  walk(walk, "/", "  ", 0);
  return os.str();
}

std::string six_digits(std::size_t k) {
  char text[32];
  std::snprintf(text, sizeof text, "%06zu", k);
  return text;
}

}  // namespace chutelab
