// HDF5 back-end: the streaming reader of one log group, and the listing of a file's logs.
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hdf5_common.hpp"
#include "hdf5_direct.hpp"
#include "internal.hpp"

namespace dteach::log {

namespace fs = std::filesystem;
using namespace detail::hdf5;

namespace {

static_assert(sizeof(int) == 4, "Eigen::VectorXi state codes are read as H5T_NATIVE_INT (int32)");

class Hdf5LogReader final : public LogReader {
 public:
  Hdf5LogReader(const LogRef& ref, const ReadOptions& options) : where_(detail::where_of(ref)) {
    QuietErrors quiet;
    header_.ref = ref;
    if (ref.log.empty()) input_fail(where_, "log name is empty");
    if (ref.log.find('/') != std::string::npos) {
      input_fail(where_, "log name contains '/'; logs are top-level groups");
    }
    file_ = open_file_readonly(ref.file, where_);
    check_root_attributes(file_.get(), where_);

    const htri_t exists = H5Lexists(file_.get(), ref.log.c_str(), H5P_DEFAULT);
    Handle group;
    if (exists > 0) group = Handle(H5Gopen2(file_.get(), ref.log.c_str(), H5P_DEFAULT), H5Gclose);
    if (!group.valid()) {
      H5Eclear2(H5E_DEFAULT);
      std::string have;
      for (const auto& n : root_group_names(file_.get(), where_))
        have += (have.empty() ? "" : ", ") + n;
      input_fail(where_, "no log group of that name in the file (log groups: " +
                             (have.empty() ? std::string("none") : have) + ")");
    }
    header_.meta = read_metadata(group.get());
    header_.meta.name = ref.log;
    read_datasets(group.get());

    Layout& layout = header_.layout;
    validate_layout(layout, header_.meta, where_);
    if (header_.meta.dof == 0) header_.meta.dof = layout.dof;

    // Only the ends of t are read here: labels are checked against them before any block.
    auto read_t = [this](Index row) {
      double v = 0.0;
      read_rows(t_, H5T_NATIVE_DOUBLE, &v, row, 1, 0, where_);
      if (!std::isfinite(v)) {
        Where w = where_;
        w.row = static_cast<long long>(row);
        w.column = "t";
        input_fail(w, "timestamp is not finite");
      }
      return v;
    };
    header_.t_first = read_t(0);
    header_.t_last = read_t(header_.samples - 1);
    if (labels_) {
      header_.labels = read_labels(*labels_, layout.dof, where_);
      labels_.reset();
    }
    validate_labels(header_.labels, header_.t_first, header_.t_last, layout.dof, where_);
    read_sidecar();
    validator_.emplace(layout, options);
    plan_reads();
  }

  ~Hdf5LogReader() override {
    // Close inside the guard: member destructors would run after it is gone.
    QuietErrors quiet;
    t_ = Dataset{};
    for (auto& c : channels_) c.reset();
    state_.reset();
    labels_.reset();
    file_.reset();
  }
  Hdf5LogReader(const Hdf5LogReader&) = delete;
  Hdf5LogReader& operator=(const Hdf5LogReader&) = delete;

  [[nodiscard]] const LogHeader& header() const noexcept override { return header_; }

  /// Labels written beside the file (hand-labelled after a conversion) label a one-log file
  /// whose log has none of its own. A sidecar equal to the log's own labels (what converting
  /// the log to CSV beside it leaves) is fine; different labels, or an unlabelled log of a
  /// several-log file beside a sidecar, are refused rather than one source silently ignored.
  void read_sidecar() {
    const fs::path sidecar = labels_sidecar_path(header_.ref.file);
    std::error_code ec;
    if (!fs::exists(sidecar, ec)) return;
    const std::string side = "a labels sidecar '" + sidecar.string() + "' lies beside this file";
    const std::vector<std::string> logs = detail::list_hdf5_logs(header_.ref.file);
    if (logs.size() != 1) {
      if (!header_.labels.empty()) return;  // the sidecar belongs to a CSV export of one log
      input_fail(where_, side + " but the file has " + std::to_string(logs.size()) +
                             " logs and this one has no labels; a sidecar labels a file of one "
                             "log (write each log to its own file with dteach convert --log NAME)");
    }
    std::vector<Label> labels = detail::read_labels_sidecar(sidecar, header_.ref, header_);
    if (header_.labels.empty()) {
      header_.labels = std::move(labels);
    } else if (labels != header_.labels) {
      input_fail(where_, side + " with " + std::to_string(labels.size()) +
                             " labels that differ from the log's own " +
                             std::to_string(header_.labels.size()) +
                             "; keep one source (delete or rename the sidecar)");
    }
  }
  [[nodiscard]] long long non_finite_count() const noexcept override {
    return validator_->non_finite_count();
  }

  bool next(SampleBlock& block, Index max_rows) override {
    QuietErrors quiet;
    if (failed_) input_fail(where_, "reading cannot continue after an earlier error");
    if (max_rows < 1) {
      throw ConfigError("LogReader::next: max_rows = " + std::to_string(max_rows) +
                        ", must be >= 1");
    }
    const Layout& layout = header_.layout;
    const Index rows = std::min(max_rows, header_.samples - pos_);
    block.first = pos_;
    block.resize(layout, rows);
    if (rows == 0) return false;
    // Stays set if anything below throws: a half-read block must not be continued silently.
    failed_ = true;
    // The same datasets in the same order as plan_reads() planned them.
    std::size_t n = 0;
    requests_[n++].buf = block.t.data();
    for (Channel c : kAllChannels) {
      if (layout.has_channel(c)) requests_[n++].buf = block[c].data();
    }
    if (layout.has_state) requests_[n++].buf = block.state.data();
    chunks_.read(std::span(requests_.data(), n), pos_, rows, where_);
    validator_->check(block, where_, pos_);
    pos_ += rows;
    failed_ = false;
    return true;
  }

 private:
  Metadata read_metadata(hid_t group) {
    Metadata meta;
    const auto names = attribute_names(group, where_);
    // schema_version first: a newer file should fail with the version message, not a symptom.
    if (std::find(names.begin(), names.end(), "schema_version") != names.end()) {
      const long long v =
          read_integer_attr(open_attr(group, "schema_version", "group", where_), where_);
      check_schema_version(v, "group", where_);
      meta.schema_version = static_cast<int>(v);
    } else {
      meta.schema_version = 1;
    }
    for (const auto& name : names) {
      if (name == "schema_version") continue;
      const Attr a = open_attr(group, name, "group", where_);
      if (name == "robot") {
        meta.robot = read_string_attr(a, where_);
      } else if (name == "source") {
        meta.source = read_string_attr(a, where_);
      } else if (name == "dof") {
        const long long v = read_integer_attr(a, where_);
        if (v < 0 || v > kMaxJoints) {
          input_fail(where_, "group attribute 'dof' is " + std::to_string(v) +
                                 ", expected a joint count 1.." + std::to_string(kMaxJoints) +
                                 " (0 = unknown)");
        }
        meta.dof = static_cast<int>(v);
      } else if (name == "nominal_rate_hz") {
        const double v = read_number_attr(a, where_);
        if (!std::isfinite(v) || v < 0.0) {
          input_fail(where_, "group attribute 'nominal_rate_hz' is " + std::to_string(v) +
                                 ", expected a finite rate >= 0 Hz (0 = unknown)");
        }
        meta.nominal_rate_hz = v;
      } else if (auto s = try_read_string(a)) {
        meta.extra[name] = std::move(*s);
      }
      // Other non-string attributes are ignored: newer or foreign writers may add them.
      H5Eclear2(H5E_DEFAULT);
    }
    return meta;
  }

  /// Which datasets the direct chunk path decodes (hdf5_direct.hpp), once per reader.
  void plan_reads() {
    const Layout& layout = header_.layout;
    auto add = [this](Dataset& d, hid_t mem_type, int cols, std::optional<ChunkPlan>& plan) {
      plan = plan_direct(d, mem_type, cols);
      RowRequest r;
      r.d = &d;
      r.plan = plan ? &*plan : nullptr;
      r.mem_type = mem_type;
      r.cols = cols;
      requests_.push_back(r);
    };
    add(t_, H5T_NATIVE_DOUBLE, 0, plans_[0]);
    for (Channel c : kAllChannels) {
      if (!layout.has_channel(c)) continue;
      add(*channels_[static_cast<size_t>(c)], H5T_NATIVE_DOUBLE, layout.dof,
          plans_[1 + static_cast<size_t>(c)]);
    }
    if (layout.has_state) add(*state_, H5T_NATIVE_INT, 0, plans_[1 + kChannelCount]);
  }

  void read_datasets(hid_t group) {
    auto t = open_dataset(group, "t", where_);
    if (!t)
      input_fail(where_, "dataset 't' is missing (required: t, q, dq and tau_J and/or tau_ext)");
    t_ = std::move(*t);
    if (t_.cls != H5T_FLOAT) {
      input_fail(where_,
                 "dataset 't' has " + class_name(t_.cls) + " type, expected floating point (s)");
    }
    if (t_.dims.size() != 1) {
      input_fail(where_, "dataset 't' has shape " + shape_str(t_.dims) +
                             ", expected (N): one timestamp per sample");
    }
    const hsize_t n = t_.dims[0];
    if (n == 0) input_fail(where_, "dataset 't' is empty; a log needs at least one sample");
    header_.samples = static_cast<Index>(n);

    Layout& layout = header_.layout;
    hsize_t dof = 0;
    for (Channel c : kAllChannels) {
      const std::string name(channel_name(c));
      auto d = open_dataset(group, name, where_);
      layout.set_channel(c, d.has_value());
      if (!d) {
        if (c == Channel::q || c == Channel::dq) {
          input_fail(where_, "dataset " + squote(name) + " is missing (q and dq are required)");
        }
        continue;
      }
      if (d->cls != H5T_FLOAT) {
        input_fail(where_, "dataset " + squote(name) + " has " + class_name(d->cls) +
                               " type, expected floating point (" + std::string(channel_unit(c)) +
                               ")");
      }
      if (c == Channel::q) {
        if (d->dims.size() != 2 || d->dims[0] != n) {
          input_fail(where_, "dataset 'q' has shape " + shape_str(d->dims) + ", expected (" +
                                 std::to_string(n) + ", dof) with " + std::to_string(n) +
                                 " rows like t");
        }
        dof = d->dims[1];
        if (dof < 1 || dof > static_cast<hsize_t>(kMaxJoints)) {
          input_fail(where_, "dataset 'q' has shape " + shape_str(d->dims) + ": joint count " +
                                 std::to_string(dof) + " is outside 1.." +
                                 std::to_string(kMaxJoints));
        }
        layout.dof = static_cast<int>(dof);
      } else if (d->dims != std::vector<hsize_t>{n, dof}) {
        input_fail(where_, "dataset " + squote(name) + " has shape " + shape_str(d->dims) +
                               ", expected " + shape_str({n, dof}) +
                               " (rows from t, joints from q)");
      }
      channels_[static_cast<size_t>(c)] = std::move(*d);
    }

    if (auto s = open_dataset(group, "state", where_)) {
      if (s->cls != H5T_INTEGER) {
        input_fail(where_, "dataset 'state' has " + class_name(s->cls) +
                               " type, expected integer behaviour-state codes");
      }
      if (s->dims != std::vector<hsize_t>{n}) {
        input_fail(where_, "dataset 'state' has shape " + shape_str(s->dims) + ", expected " +
                               shape_str({n}) + " like t");
      }
      layout.has_state = true;
      state_ = std::move(*s);
    }
    labels_ = open_dataset(group, "labels", where_);
  }

  LogHeader header_;
  Where where_;
  Handle file_;
  Dataset t_;
  std::array<std::optional<Dataset>, kChannelCount> channels_;
  std::optional<Dataset> state_;
  std::optional<Dataset> labels_;
  std::optional<SampleValidator> validator_;
  std::array<std::optional<ChunkPlan>, kChannelCount + 2> plans_;  // t, channels, state
  std::vector<RowRequest> requests_;
  ChunkReader chunks_;
  Index pos_ = 0;
  bool failed_ = false;
};

}  // namespace

std::vector<std::string> detail::list_hdf5_logs(const fs::path& file) {
  QuietErrors quiet;
  Where where;
  where.file = file.string();
  const Handle f = open_file_readonly(file, where);
  auto names = root_group_names(f.get(), where);
  if (names.empty()) {
    input_fail(where,
               "contains no log groups (format v1 has one group per log at the root; see "
               "docs/formats.md)");
  }
  return names;
}

std::unique_ptr<LogReader> detail::open_hdf5_log(const LogRef& ref, const ReadOptions& options) {
  if (options.columns) {
    throw InputError(context_message(
        detail::where_of(ref), "a column map applies to CSV logs in another layout; this HDF5 "
                               "log has dteach's own layout (read it without --columns)"));
  }
  return std::make_unique<Hdf5LogReader>(ref, options);
}

}  // namespace dteach::log
