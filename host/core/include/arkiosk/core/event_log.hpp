#pragma once
// The event stream: what the appliance did, for programs to read (the HIL, fault and
// scenario tests; a fleet monitor) instead of the log's wording, which is for people.
//
// JSON lines, one object per event, each written whole by one write(2) as it happens:
//   {"t_ns":123456789012,"type":"device_lost","device":"tracker","reason":"...","frame":412}
// t_ns is CLOCK_MONOTONIC in nanoseconds, the clock every camera frame and tracker sample is
// stamped on, so an event can be set beside a frame's capture time. docs/events.md lists
// every type and its fields. Every error the log reports is an event too ("error", with
// its module and message).
//
// The stream is off until open_events() (the --events PATH option); emit_event() then
// costs nothing but building its fields. Never emitted inside the real-time loop.
#include <filesystem>
#include <string_view>

#include <nlohmann/json.hpp>

#include "arkiosk/core/error.hpp"

namespace arkiosk {

// Starts the process's stream in PATH (created, or truncated: one run, one stream), and
// mirrors the log's errors into it (those the log level lets through, from then on).
// PATH must be a file or a character device. Errors: io, naming the path. Opening it
// again moves it.
Status open_events(const std::filesystem::path& path);

// Whether a stream is open.
bool events_open();

// Appends {"t_ns": now, "type": type, ...fields}; fields must be an object (or null).
// A failed write (a full disk) is reported once in the log and never stops the caller.
void emit_event(std::string_view type, const nlohmann::json& fields = nlohmann::json::object());

// Appends the events of another stream (a child process's, now ended), each with `extra`'s
// fields added and its own t_ns kept: how `demo` includes the runs it starts. The lines
// stay in time order only if this process emitted nothing while the child ran (demo
// waits on it). Lines that are not events are skipped. Errors: as read_file().
Status forward_events(const std::filesystem::path& path, const nlohmann::json& extra);

// Closes the stream (at exit; further events are dropped).
void close_events();

}  // namespace arkiosk
