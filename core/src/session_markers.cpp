// A session's markers.csv read through its index a block of frames at a time (ctr/session.h,
// MarkerStream).

#include <algorithm>
#include <limits>

#include "ctr/markers.h"
#include "ctr/session.h"

namespace ctr::session {

namespace {

StreamLayout markerLayout() {
    StreamLayout layout;
    layout.frames = true;
    layout.wordColumn = "marker";
    layout.word = &markerNameCell;
    return layout;
}

/// Appends the frames of `part` to `all`, both on `names` (part's names a prefix of them).
void appendFrames(MarkerSeries& all, const MarkerSeries& part, double from, double to) {
    const std::size_t n = all.names.size(), m = part.markers();
    for (std::size_t f = 0; f < part.frames(); ++f) {
        if (part.t[f] < from || part.t[f] > to) continue;
        all.t.push_back(part.t[f]);
        for (std::size_t k = 0; k < n; ++k)
            all.p.push_back(k < m ? Vec3(part.at(f, k)) : Vec3(Vec3::Constant(std::numeric_limits<double>::quiet_NaN())));
    }
}

}  // namespace

MarkerStream::MarkerStream(std::string path) : m_rows(std::move(path), markerLayout()) {
    for (const char* c : {"x", "y", "z"})
        if (m_rows.column(c) < 0) throw SessionError(m_rows.path() + ":1: no column '" + c + "'");
    if (m_rows.blockCount() > 0) readFrames(0);
}

MarkerStream::~MarkerStream() = default;

MarkerSeries MarkerStream::readFrames(std::size_t i, MarkerReadReport* report) {
    if (m_names.empty() && i > 0) readFrames(0);  // the first block's markers number first
    const IndexBlock& b = m_rows.block(i);
    const std::string bytes = m_rows.readBlockBytes(i);
    MarkerReadOptions options;
    options.tolerant = true;
    MarkerSeries series;
    try {
        series = parseMarkerCsvRows(bytes, m_rows.header(), m_names, m_rows.path(), b.firstLine, options, report);
    } catch (const CsvError& e) {
        throw SessionError(e.what());
    }
    // The frames lie inside the indexed block (a sidecar of another file is an error, never
    // frames under the wrong time).
    if (series.frames() > 0 && !(series.t.front() >= b.t0 && series.t.back() <= b.t1))
        throw SessionError(m_rows.path() + ": block " + std::to_string(i) +
                           " is not what its index says (the file or its index changed?)");
    return series;
}

MarkerSeries MarkerStream::readRange(double from, double to, MarkerReadReport* report) {
    std::vector<MarkerSeries> parts;
    if (m_rows.blockCount() > 0 && from <= to) {
        for (std::size_t i = m_rows.blockAt(from); i < m_rows.blockCount() && m_rows.block(i).t0 <= to; ++i)
            parts.push_back(readFrames(i, report));
    }
    MarkerSeries all;
    all.names = m_names;
    for (const MarkerSeries& part : parts) appendFrames(all, part, from, to);
    return all;
}

}  // namespace ctr::session
