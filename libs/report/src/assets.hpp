#pragma once
/// The files a report page embeds, compiled in (cmake/embed_report_assets.cmake).
#include <string_view>

namespace dteach::report::detail {

struct Assets {
  std::string_view page_js;
  std::string_view page_css;
  std::string_view uplot_js;       ///< empty: built without uPlot (scripts/setup not run)
  std::string_view uplot_css;
  std::string_view uplot_license;  ///< the package's LICENSE (MIT)
  std::string_view uplot_version;  ///< from the package's package.json
};
[[nodiscard]] const Assets& assets() noexcept;

}  // namespace dteach::report::detail
