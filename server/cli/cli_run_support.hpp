// The parts of `quadlab run` (cli_run.cpp: its flags, the request they make, RunMain):
// cli_run_request.cpp turns each flag into its field of the request (the body of POST
// /api/simulate) and an error back into the words of the command line; cli_run_report.cpp runs
// the decoded request and writes the series and the tables.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "batch.hpp"
#include "codec.hpp"
#include "simulate_fields.hpp"

namespace quadlab::run_cli {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// What the command line says besides the request.
struct RunOptions {
  std::string format, out, gainset, data_dir;
  unsigned threads{0};
  bool quiet{false}, list{false}, data_given{false};
};

// cli_run_request.cpp:
/// A finite number, the whole of `s`; else a usage error naming `what`.
double ParseNumber(const std::string& what, const std::string& s);
/// doc[path] for a dotted path ("sweep.seeds" -> doc["sweep"]["seeds"]).
Json& At(Json& doc, std::string_view path);
/// The JSON value of one field from its flag's occurrences (SimulateField::Form).
Json FieldValue(const SimulateField& f, const std::vector<std::string>& given);
/// A decoder's or runner's error in the words of the command line.
UsageError AsUsageError(const ApiError& e);
/// The range of a field for its usage line, with the command line's limits ("" when the
/// request's other fields set it).
std::string RangeText(const SimulateField& f, const DecodeLimits& lim);

// cli_run_report.cpp:
/// --list: the scenarios and the controllers.
void PrintList();
/// Runs a sweep, writes its JSON to `out` ("" none, "-" standard output) and prints its table.
int RunSweepAndReport(const SimulateSpec& spec, const RunOptions& opt, const std::string& out);
/// Runs a single request, writes its series to `out` as `format` (csv, json) and prints the
/// metrics table; 1 if a vehicle failed.
int RunSingleAndReport(const SimulateSpec& spec, const RunOptions& opt, const std::string& out,
                       const std::string& format);

}  // namespace quadlab::run_cli
