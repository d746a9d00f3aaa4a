// The page: its data block (every log's part, the score summary, the sessions' timelines and
// statistics) and the HTML around it with uPlot and the page's script embedded.
#include <nlohmann/json.hpp>
#include <string>

#include "assets.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "internal.hpp"

namespace dteach::report {

bool have_uplot() noexcept { return !detail::assets().uplot_js.empty(); }
std::string uplot_version() { return std::string(detail::assets().uplot_version); }

namespace {

/// Every '<' of the data as "\u003c" (JSON has '<' only inside strings, where that escape is the
/// same text): "</script" would end the data block, and "<!--" followed later by "<script" puts
/// the HTML parser into a state where the block's own end tag no longer ends it, so the page's
/// scripts were swallowed and it stayed blank.
std::string script_safe(std::string s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

std::string escape_html(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

std::string page_data(const std::vector<Source>& sources, const Options& options,
                      PageStats* stats) {
  options.validate();
  PageStats st;
  scoring::ScoreSummary summary;
  summary.params = options.params;
  summary.options.force_free = options.force_free;
  const recognizer::ParamSets log_sets{options.params, options.force_free.value_or(options.params)};
  const recognizer::ParamSets session_sets{
      options.session_params, options.session_force_free.value_or(options.session_params)};
  std::string logs_json, sources_json;
  int index = 0;
  for (std::size_t si = 0; si < sources.size(); ++si) {
    const Source& src = sources[si];
    const bool session = src.kind != SourceKind::logs;
    std::string ids;
    for (const auto& ref : src.logs) {
      const recognizer::ParamSets& sets = session ? session_sets : log_sets;
      detail::LogPart part = detail::log_part(ref, sets, options, index);
      if (sets.per_state() && !part.per_state && st.locked_only++ == 0) {
        st.first_locked_only = "file '" + ref.file.string() + "', log '" + ref.log + "'";
      }
      if (index) logs_json += ',';
      logs_json += part.json;
      if (!ids.empty()) ids += ',';
      ids += std::to_string(index);
      ++index;
      st.logs += 1;
      st.samples += part.samples;
      st.rows += part.rows;
      st.window_rows += part.window_rows;
      st.candidates += part.candidates;
      st.false_negatives += part.score.total.fn;
      scoring::accumulate(summary, std::move(part.score));
    }
    if (si) sources_json += ',';
    sources_json += "{\"path\":";
    detail::append_json_string(sources_json, src.path.string());
    sources_json += ",\"kind\":\"";
    sources_json += to_string(src.kind);
    sources_json += "\",\"logs\":[" + ids + "]";
    if (!src.timeline.empty()) {
      const detail::Table t = detail::read_timeline(src.timeline);
      try {
        sources_json +=
            ",\"timeline\":" + nlohmann::json{{"header", t.header}, {"rows", t.rows}}.dump();
      } catch (const nlohmann::json::type_error&) {
        // dump() refuses text that is not UTF-8 (every timeline dteach writes is).
        throw InputError("file '" + src.timeline.string() +
                         "': not UTF-8 text (a timeline written by dteach teach or replay is)");
      }
    }
    if (!src.stats.empty()) {
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(read_text_file(src.stats, "replay statistics"));
      } catch (const nlohmann::json::exception& e) {
        throw InputError("file '" + src.stats.string() + "': not JSON: " + e.what());
      }
      sources_json += ",\"stats\":" + j.dump();
    }
    sources_json += '}';
  }
  std::string data = "{\"schema\":\"dteach.report/2\",\"generator\":";
  detail::append_json_string(data, options.generator);
  data += ",\"uplot\":";
  detail::append_json_string(data, uplot_version());
  data += ",\"sources\":[" + sources_json + "],\"logs\":[" + logs_json + "],\"score\":";
  data += summary.to_json();
  data += '}';
  if (stats) *stats = st;
  return script_safe(std::move(data));
}

Page build_page(const std::vector<Source>& sources, const Options& options) {
  if (!have_uplot()) {
    throw ConfigError("built without uPlot: run scripts/setup and reconfigure");
  }
  const auto& a = detail::assets();
  Page page;
  const std::string data = page_data(sources, options, &page.stats);
  const std::string version = std::string(a.uplot_version);
  std::string& h = page.html;
  h.reserve(data.size() + a.uplot_js.size() + a.page_js.size() + 16384);
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       "<meta name=\"generator\" content=\"";
  h += escape_html(options.generator);
  h += "\">\n<title>dteach report</title>\n";
  // Installed before any other script, so that an error anywhere lands in the DOM, where the
  // browser test reads it.
  h += "<script>window.dteachErrors=[];window.onerror=function(m,s,l,c){"
       "window.dteachErrors.push(m+' at '+l+':'+c);"
       "document.documentElement.setAttribute('data-js-errors',JSON.stringify(window.dteachErrors));};"
       "window.addEventListener('unhandledrejection',function(e){window.onerror(String(e.reason),'',0,0);});"
       "</script>\n<style>\n";
  h += a.uplot_css;
  h += "\n</style>\n<style>\n";
  h += a.page_css;
  h += "\n</style>\n</head>\n<body>\n<div id=\"app\"></div>\n"
       "<script id=\"dteach-data\" type=\"application/json\">";
  h += data;
  h += "</script>\n<script>/* uPlot " + version +
       " (MIT licence, https://github.com/leeoniya/uPlot; text at the end of the page) */\n";
  h += a.uplot_js;
  h += "\n</script>\n<script>\n";
  h += a.page_js;
  h += "\n</script>\n<footer><p>Made by ";
  h += escape_html(options.generator);
  h += " with uPlot " + version +
       " embedded (MIT licence). Everything this page shows is inside it: it opens from disk "
       "with no network.</p>\n<details><summary>uPlot " + version +
       " licence</summary><pre>";
  h += escape_html(a.uplot_license);
  h += "</pre></details></footer>\n</body>\n</html>\n";
  page.stats.bytes = static_cast<long long>(h.size());
  return page;
}

}  // namespace dteach::report
