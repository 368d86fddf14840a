// Conversions between JSON and Python, NumPy views.
#include "common.hpp"

namespace grainpile::python {

py::object toPython(const nlohmann::json& j) {
  using nlohmann::json;
  switch (j.type()) {
    case json::value_t::null: return py::none();
    case json::value_t::boolean: return py::bool_(j.get<bool>());
    case json::value_t::number_integer: return py::int_(j.get<std::int64_t>());
    case json::value_t::number_unsigned: return py::int_(j.get<std::uint64_t>());
    case json::value_t::number_float: return py::float_(j.get<double>());
    case json::value_t::string: return py::str(j.get<std::string>());
    case json::value_t::array: {
      py::list out;
      for (const auto& v : j) out.append(toPython(v));
      return out;
    }
    case json::value_t::object: {
      py::dict out;
      for (const auto& [k, v] : j.items()) out[py::str(k)] = toPython(v);
      return out;
    }
    default: return py::none();
  }
}

nlohmann::json toJson(py::handle h) {
  if (h.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(h)) return h.cast<bool>();
  if (py::isinstance<py::int_>(h)) return h.cast<std::int64_t>();
  if (py::isinstance<py::float_>(h)) return h.cast<double>();
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (py::isinstance<py::dict>(h)) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [k, v] : h.cast<py::dict>()) out[py::str(k).cast<std::string>()] = toJson(v);
    return out;
  }
  if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& v : h) out.push_back(toJson(v));
    return out;
  }
  throw py::type_error("cannot convert " + py::str(py::type::of(h)).cast<std::string>() + " to JSON");
}

py::array_t<double> view(const double* data, std::size_t n, py::handle owner, bool writable) {
  py::array_t<double> a({py::ssize_t(n)}, {py::ssize_t(sizeof(double))}, data, owner);
  if (!writable) py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::array_t<double> pairView(const double* data, std::size_t n, py::handle owner, bool writable) {
  py::array_t<double> a({py::ssize_t(n), py::ssize_t(2)},
                        {py::ssize_t(sizeof(double)), py::ssize_t(n * sizeof(double))}, data, owner);
  if (!writable) py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

}  // namespace grainpile::python
