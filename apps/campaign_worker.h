#pragma once
/// What a campaign's run (campaign_run.cc) hands its configurations to: the worker process that
/// runs them one after another, the error records the run writes for a configuration that
/// ended without one, and the pipes' helpers both sides use.

#include <nlohmann/json.hpp>
#include <string>

#include "apps/campaign.h"

namespace traytwin::apps {

/// The record of configuration `config` that ended in `message`, classed as `error_class`.
nlohmann::json ErrorRecord(const Campaign& c, int config, RecordClass error_class,
                           const std::string& message);

/// "worker died: signal 9 (Killed)": how the process `who` ended
std::string SignalText(int status, const std::string& who = "worker");

/// A record as one line; text that is not UTF-8 (an exception's message) is replaced, not fatal.
std::string Dump(const nlohmann::json& record);

/// Writes all of `text` to `fd`; false when the other end is gone.
bool WriteFully(int fd, const std::string& text);

/// A worker process: reads configuration indices from `in`, runs each, leaves the record in
/// `work`/<i>.json and answers "<i>\n" on `out`, or "<i> <why>\n" when it could not write the
/// record (the parent records that as an environment error).
[[noreturn]] void WorkerMain(const Campaign& c, const std::string& work, sim::GlBackend gl, int in,
                             int out);

}  // namespace traytwin::apps
