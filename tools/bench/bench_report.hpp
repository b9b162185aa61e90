#pragma once
/// @file bench_report.hpp
/// The benchmark's figures as a Markdown table and as JSON.

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench_types.hpp"

namespace endoscan::bench {

/// "80 Hz", or "max" for back to back.
std::string rate_label(const CaseSpec& spec);

/// One Markdown table, a row per case, under a "### title" line.
void print_table(std::FILE* out, const std::string& title, const std::vector<CaseResult>& rows);

/// One line per case before it runs, so a long suite shows where it is.
void print_progress(std::FILE* out, int index, int total, const CaseSpec& spec);

nlohmann::json to_json(const CaseResult& result);
nlohmann::json to_json(const std::vector<CaseResult>& results);

}  // namespace endoscan::bench
