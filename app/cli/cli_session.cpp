// ctrsense-cli's session commands (issue 11) that need no devices: crop.
#include <charconv>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "cli.h"
#include "ctr/session.h"
#include "ctr/text.h"

namespace ctr::cli {

namespace {

using Options = std::map<std::string, std::string>;

Options toMap(const std::vector<std::pair<std::string, std::string>>& v) { return {v.begin(), v.end()}; }

std::string cropUsage() {
    return "Usage: ctrsense-cli crop --session DIR --from T0 --to T1 --out DIR2\n"
           "\n"
           "Writes the part [T0, T1] of a session (seconds from its start) as a new session\n"
           "DIR2 (it must not exist, or be empty): session.json, and of every stream the rows\n"
           "in the range, bit for bit, with their times unchanged (config.csv also keeps the\n"
           "configuration in force at T0). Prints one JSON line: {\"dir\", \"rows\": {\"wrench\",\n"
           "\"config\", \"markers\", \"estimates\", \"events\"}}.\n"
           "Exit codes: 0 written, 1 a session or file problem, 2 usage.\n";
}

}  // namespace

double parseSessionTime(std::string_view text, const std::string& what) {
    std::string_view number = text;
    if (!number.empty() && number.back() == 's') number.remove_suffix(1);
    double v = 0;
    const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), v);
    if (number.empty() || ec != std::errc() || end != number.data() + number.size() || !std::isfinite(v))
        throw UsageError(what + ": expected seconds from the session's start, got " + quoteExcerpt(text));
    return v;
}

int runCrop(const std::vector<std::string>& args, std::ostream& out) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--session", true},
                                          {"--from", true},
                                          {"--to", true},
                                          {"--out", true}},
                                         "crop"));
    if (o.count("--help") || o.count("-h")) {
        out << cropUsage();
        return kExitOk;
    }
    for (const char* required : {"--session", "--from", "--to", "--out"})
        if (!o.count(required)) throw UsageError(std::string("crop: ") + required + " is required");
    const double from = parseSessionTime(o.at("--from"), "--from");
    const double to = parseSessionTime(o.at("--to"), "--to");
    if (from > to) throw UsageError("crop: --from is after --to");
    const session::CropCounts c = session::cropSession(o.at("--session"), from, to, o.at("--out"));
    std::string text = "{\"dir\":\"";
    for (char ch : o.at("--out")) {
        if (ch == '"' || ch == '\\') text += '\\';
        text += ch;
    }
    text += "\",\"rows\":{\"wrench\":" + std::to_string(c.wrench) + ",\"config\":" + std::to_string(c.config) +
            ",\"markers\":" + std::to_string(c.markers) + ",\"estimates\":" + std::to_string(c.estimates) +
            ",\"events\":" + std::to_string(c.events) + "}}\n";
    out << text;
    return kExitOk;
}

}  // namespace ctr::cli
