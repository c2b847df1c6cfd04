#include "chutelab/core/hdf5.hpp"

#include <H5Cpp.h>

#include <algorithm>
#include <optional>
#include <sstream>
#include <system_error>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/core/version.hpp"

namespace chutelab {
namespace {

void silence_hdf5() {
  static const bool once = [] {
    H5::Exception::dontPrint();
    return true;
  }();
  (void)once;
}

template <class T>
const H5::PredType& native_type();
template <>
const H5::PredType& native_type<float>() {
  return H5::PredType::NATIVE_FLOAT;
}
template <>
const H5::PredType& native_type<double>() {
  return H5::PredType::NATIVE_DOUBLE;
}
template <>
const H5::PredType& native_type<std::int32_t>() {
  return H5::PredType::NATIVE_INT32;
}
template <>
const H5::PredType& native_type<std::int64_t>() {
  return H5::PredType::NATIVE_INT64;
}
template <>
const H5::PredType& native_type<std::uint8_t>() {
  return H5::PredType::NATIVE_UINT8;
}
template <>
const H5::PredType& native_type<std::uint16_t>() {
  return H5::PredType::NATIVE_UINT16;
}
template <>
const H5::PredType& native_type<std::uint32_t>() {
  return H5::PredType::NATIVE_UINT32;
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

std::string stored_type_name(const H5::DataSet& ds) {
  const H5T_class_t cls = ds.getTypeClass();
  const std::size_t bits = ds.getDataType().getSize() * 8;
  if (cls == H5T_FLOAT) return "float" + std::to_string(bits);
  if (cls == H5T_INTEGER) {
    const bool is_signed = ds.getIntType().getSign() != H5T_SGN_NONE;
    return (is_signed ? "int" : "uint") + std::to_string(bits);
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

// Groups and datasets both carry attributes; open either by path. (H5Object's destructor is
// protected, so the handle keeps the concrete object.)
class ObjectHandle {
 public:
  ObjectHandle(H5::H5File& file, const std::string& path) {
    if (path.empty() || path == "/") {
      group_ = file.openGroup("/");
    } else if (file.childObjType(path) == H5O_TYPE_DATASET) {
      dataset_ = file.openDataSet(path);
    } else {
      group_ = file.openGroup(path);
    }
  }
  H5::H5Object* operator->() {
    return dataset_ ? static_cast<H5::H5Object*>(&*dataset_) : static_cast<H5::H5Object*>(&*group_);
  }
  H5::H5Object& operator*() { return *operator->(); }

 private:
  std::optional<H5::Group> group_;
  std::optional<H5::DataSet> dataset_;
};

ObjectHandle open_object(H5::H5File& file, const std::string& path) {
  return {file, path};
}

bool link_exists(H5::H5File& file, const std::string& path) {
  if (path.empty() || path == "/") return true;
  // Every prefix must exist for H5Lexists to answer without error.
  std::size_t pos = 0;
  while (true) {
    pos = path.find('/', pos + 1);
    const std::string prefix = path.substr(0, pos);
    if (!prefix.empty() && prefix != "/" &&
        H5Lexists(file.getId(), prefix.c_str(), H5P_DEFAULT) <= 0) {
      return false;
    }
    if (pos == std::string::npos) return true;
  }
}

void ensure_parent_groups(H5::H5File& file, const std::string& path) {
  std::size_t pos = 0;
  while ((pos = path.find('/', pos + 1)) != std::string::npos) {
    const std::string prefix = path.substr(0, pos);
    if (!link_exists(file, prefix)) file.createGroup(prefix);
  }
}

void write_attribute(H5::H5Object& object, const std::string& key, const AttributeValue& value) {
  if (object.attrExists(key)) object.removeAttr(key);
  const H5::DataSpace scalar(H5S_SCALAR);
  if (const auto* s = std::get_if<std::string>(&value)) {
    const H5::StrType str_type(H5::PredType::C_S1, H5T_VARIABLE);
    object.createAttribute(key, str_type, scalar).write(str_type, *s);
  } else if (const auto* d = std::get_if<double>(&value)) {
    object.createAttribute(key, H5::PredType::NATIVE_DOUBLE, scalar)
        .write(H5::PredType::NATIVE_DOUBLE, d);
  } else {
    const auto* i = std::get_if<std::int64_t>(&value);
    object.createAttribute(key, H5::PredType::NATIVE_INT64, scalar)
        .write(H5::PredType::NATIVE_INT64, i);
  }
}

AttributeValue read_attribute(const H5::Attribute& attr) {
  switch (attr.getTypeClass()) {
    case H5T_STRING: {
      std::string s;
      attr.read(attr.getStrType(), s);
      return s;
    }
    case H5T_FLOAT: {
      double d = 0;
      attr.read(H5::PredType::NATIVE_DOUBLE, &d);
      return d;
    }
    case H5T_INTEGER: {
      std::int64_t i = 0;
      attr.read(H5::PredType::NATIVE_INT64, &i);
      return i;
    }
    default:
      return std::string("<unsupported attribute type>");
  }
}

std::string attribute_text(const AttributeValue& v) {
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  std::ostringstream os;
  std::visit([&os](const auto& x) { os << x; }, v);
  return os.str();
}

}  // namespace

// ---------------------------------------------------------------------------------------- writer

struct H5Writer::Impl {
  H5::H5File file;
};

H5Writer::H5Writer(std::filesystem::path final_path)
    : final_path_(std::move(final_path)), tmp_path_(temporary_path(final_path_)) {
  silence_hdf5();
  try {
    impl_ = std::make_unique<Impl>(Impl{H5::H5File(tmp_path_.string(), H5F_ACC_TRUNC)});
  } catch (const H5::Exception& e) {
    throw UserError("cannot create HDF5 file", final_path_.string());
  }
}

H5Writer::~H5Writer() {
  if (committed_) return;
  try {
    if (impl_) impl_->file.close();
  } catch (const H5::Exception&) {
  }
  std::error_code ec;
  std::filesystem::remove(tmp_path_, ec);
}

template <class T>
void H5Writer::write(const std::string& name, std::span<const T> data,
                     const std::vector<std::size_t>& shape, const DatasetInfo& info) {
  std::size_t count = 1;
  for (auto n : shape) count *= n;
  CHUTELAB_ASSERT(count == data.size());
  CHUTELAB_ASSERT(!committed_);
  try {
    ensure_parent_groups(impl_->file, name);
    std::vector<hsize_t> dims(shape.begin(), shape.end());
    const H5::DataSpace space = dims.empty()
                                    ? H5::DataSpace(H5S_SCALAR)
                                    : H5::DataSpace(static_cast<int>(dims.size()), dims.data());
    H5::DataSet ds = impl_->file.createDataSet(name, native_type<T>(), space);
    if (count > 0) ds.write(data.data(), native_type<T>());
    write_attribute(ds, "unit", info.unit);
    write_attribute(ds, "description", info.description);
  } catch (const H5::Exception& e) {
    throw UserError("cannot write dataset '" + name + "': " + e.getDetailMsg(),
                    final_path_.string());
  }
}

void H5Writer::create_group(const std::string& name) {
  try {
    ensure_parent_groups(impl_->file, name);
    if (!link_exists(impl_->file, name)) impl_->file.createGroup(name);
  } catch (const H5::Exception& e) {
    throw UserError("cannot create group '" + name + "': " + e.getDetailMsg(),
                    final_path_.string());
  }
}

void H5Writer::set_attribute(const std::string& object, const std::string& key,
                             const AttributeValue& value) {
  try {
    auto obj = open_object(impl_->file, object);
    write_attribute(*obj, key, value);
  } catch (const H5::Exception& e) {
    throw UserError("cannot write attribute '" + key + "' of '" + object + "': " + e.getDetailMsg(),
                    final_path_.string());
  }
}

void H5Writer::write_provenance(const std::string& parameters) {
  set_attribute("/", "chutelab_version", std::string(version_string()));
  set_attribute("/", "git_hash", std::string(git_hash()));
  set_attribute("/", "command_line", run_context().command_line);
  set_attribute("/", "created_utc", utc_timestamp());
  set_attribute("/", "parameters", parameters);
}

void H5Writer::commit() {
  CHUTELAB_ASSERT(!committed_);
  try {
    impl_->file.close();
  } catch (const H5::Exception& e) {
    throw UserError("cannot close HDF5 file: " + e.getDetailMsg(), final_path_.string());
  }
  rename_into_place(tmp_path_, final_path_);
  committed_ = true;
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
  mutable H5::H5File file;
};

H5Reader::H5Reader(std::filesystem::path path) : path_(std::move(path)) {
  silence_hdf5();
  std::error_code ec;
  if (!std::filesystem::exists(path_, ec)) throw UserError("no such file", path_.string());
  try {
    if (!H5::H5File::isHdf5(path_.string())) throw UserError("not an HDF5 file", path_.string());
    impl_ = std::make_unique<Impl>(Impl{H5::H5File(path_.string(), H5F_ACC_RDONLY)});
  } catch (const H5::Exception&) {
    throw UserError("cannot open HDF5 file", path_.string());
  }
}

H5Reader::~H5Reader() = default;

bool H5Reader::exists(const std::string& name) const {
  return link_exists(impl_->file, name);
}

std::vector<std::size_t> H5Reader::shape(const std::string& name) const {
  if (!exists(name)) throw UserError("missing dataset '" + name + "'", path_.string());
  try {
    const H5::DataSpace space = impl_->file.openDataSet(name).getSpace();
    std::vector<hsize_t> dims(static_cast<std::size_t>(space.getSimpleExtentNdims()));
    if (!dims.empty()) space.getSimpleExtentDims(dims.data());
    return {dims.begin(), dims.end()};
  } catch (const H5::Exception& e) {
    throw UserError("'" + name + "' is not a readable dataset", path_.string());
  }
}

template <class T>
std::vector<T> H5Reader::read(const std::string& name,
                              const std::vector<std::int64_t>& expected_shape) const {
  const std::vector<std::size_t> dims = shape(name);
  try {
    H5::DataSet ds = impl_->file.openDataSet(name);
    const std::string stored = stored_type_name(ds);
    if (stored != type_name<T>()) {
      throw UserError("dataset '" + name + "' has type " + stored + ", expected " + type_name<T>(),
                      path_.string());
    }
    if (!expected_shape.empty()) {
      bool ok = expected_shape.size() == dims.size();
      for (std::size_t k = 0; ok && k < dims.size(); ++k) {
        ok = expected_shape[k] == kAnyExtent ||
             static_cast<std::size_t>(expected_shape[k]) == dims[k];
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
    std::size_t count = 1;
    for (auto n : dims) count *= n;
    std::vector<T> out(count);
    if (count > 0) ds.read(out.data(), native_type<T>());
    return out;
  } catch (const H5::Exception& e) {
    throw UserError("cannot read dataset '" + name + "': " + e.getDetailMsg(), path_.string());
  }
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
  try {
    return open_object(impl_->file, object)->attrExists(key);
  } catch (const H5::Exception&) {
    return false;
  }
}

AttributeValue H5Reader::attribute(const std::string& object, const std::string& key) const {
  if (!has_attribute(object, key)) {
    throw UserError("missing attribute '" + key + "' of '" + object + "'", path_.string());
  }
  try {
    return read_attribute(open_object(impl_->file, object)->openAttribute(key));
  } catch (const H5::Exception& e) {
    throw UserError("cannot read attribute '" + key + "' of '" + object + "'", path_.string());
  }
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
  try {
    H5::Group g = impl_->file.openGroup(group.empty() ? "/" : group);
    std::vector<std::string> names;
    for (hsize_t k = 0; k < g.getNumObjs(); ++k) names.push_back(g.getObjnameByIdx(k));
    std::sort(names.begin(), names.end());
    return names;
  } catch (const H5::Exception&) {
    throw UserError("missing group '" + group + "'", path_.string());
  }
}

std::string H5Reader::describe() const {
  std::ostringstream os;
  const auto list_attributes = [&](const std::string& path, const std::string& indent) {
    auto obj = open_object(impl_->file, path);
    for (int k = 0; k < obj->getNumAttrs(); ++k) {
      const H5::Attribute attr = obj->openAttribute(static_cast<unsigned>(k));
      std::string text = attribute_text(read_attribute(attr));
      if (text.size() > 200) text = text.substr(0, 200) + "...";
      std::replace(text.begin(), text.end(), '\n', ' ');
      os << indent << "@" << attr.getName() << " = " << text << "\n";
    }
  };
  const auto walk = [&](const auto& self, const std::string& group,
                        const std::string& indent) -> void {
    for (const auto& name : members(group)) {
      const std::string path = (group == "/" ? "" : group) + "/" + name;
      if (impl_->file.childObjType(path) == H5O_TYPE_DATASET) {
        H5::DataSet ds = impl_->file.openDataSet(path);
        const DatasetInfo di = info(path);
        os << indent << name << "  " << stored_type_name(ds) << " " << shape_string(shape(path));
        if (!di.unit.empty()) os << " [" << di.unit << "]";
        if (!di.description.empty()) os << "  " << di.description;
        os << "\n";
      } else {
        os << indent << name << "/\n";
        list_attributes(path, indent + "  ");
        self(self, path, indent + "  ");
      }
    }
  };
  try {
    os << path_.string() << "\n";
    list_attributes("/", "  ");
    walk(walk, "/", "  ");
  } catch (const H5::Exception& e) {
    throw UserError("cannot list HDF5 file: " + e.getDetailMsg(), path_.string());
  }
  return os.str();
}

}  // namespace chutelab
