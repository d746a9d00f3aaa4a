#pragma once
/// Machine-readable and human-readable listings of recognizer events.
#include <string>
#include <vector>

#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer {

/// Events of one log, with the log's identity.
struct LogEvents {
  std::string file;
  std::string log;
  Result result;
};

/// Text table: one line per event (describe()), then counts by outcome.
[[nodiscard]] std::string events_text(const std::vector<LogEvents>& logs);
/// CSV with header file,log,outcome,reason,joint,t_start,t_p1,p1,ratio,c2,t_p2,p2,t_v,t_decided,
/// int_v,int_f (joint 1-based; empty cells for absent numbers; shortest round-trip doubles).
[[nodiscard]] std::string events_csv(const std::vector<LogEvents>& logs);
/// JSON: {"params": {...}, "logs": [{"file","log","samples","events":[...]}]}.
[[nodiscard]] std::string events_json(const std::vector<LogEvents>& logs, const Params& params);

}  // namespace dteach::recognizer
