#include "widgets/marker_error_table.h"

#include <QHeaderView>
#include <QLabel>
#include <QTableWidget>
#include <QVBoxLayout>
#include <cmath>
#include <limits>

namespace ctr::ui {

namespace {
QString mm(double v) { return QString::fromStdString(formatMm(v)); }

QTableWidgetItem* cell(const QString& text, bool number = true) {
    auto* item = new QTableWidgetItem(text);
    item->setFlags(Qt::ItemIsSelectable | Qt::ItemIsEnabled);
    if (number) item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    return item;
}
}  // namespace

MarkerErrorTable::MarkerErrorTable(QWidget* parent)
    : QWidget(parent), m_cursorT(std::numeric_limits<double>::quiet_NaN()) {
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    m_table = new QTableWidget(this);
    m_table->verticalHeader()->setVisible(false);
    m_table->setEditTriggers(QAbstractItemView::NoEditTriggers);
    m_summary = new QLabel(this);
    m_summary->setWordWrap(true);
    m_summary->setTextInteractionFlags(Qt::TextSelectableByMouse);
    m_cursor = new QLabel(this);
    layout->addWidget(m_cursor);
    layout->addWidget(m_table, 1);
    layout->addWidget(m_summary);
    rebuild();
}

MarkerErrorTable::~MarkerErrorTable() = default;

void MarkerErrorTable::setEvaluation(std::shared_ptr<const session::SessionEvaluation> e,
                                     const QString& label) {
    m_a = Shown{};
    if (e) {
        m_a.entries = entryFigures(*e);
        m_a.e = std::move(e);
        m_a.label = label;
    }
    if (m_b.e) {
        auto b = m_b.e;
        const QString bl = m_b.label;
        setComparison(std::move(b), bl);  // rematched against the new rows (rebuilds)
        return;
    }
    rebuild();
}

void MarkerErrorTable::setComparison(std::shared_ptr<const session::SessionEvaluation> e,
                                     const QString& label) {
    m_b = Shown{};
    if (e && m_a.e) {
        m_b.entries = entryFigures(*e);
        // Matched by name: a re-estimate may have been run with another correspondence.
        for (const MarkerCorrespondence& c : m_a.e->correspondence) {
            int found = -1;
            for (std::size_t k = 0; k < e->correspondence.size(); ++k)
                if (e->correspondence[k].name == c.name) found = static_cast<int>(k);
            m_b.entryOfRow.push_back(found);
        }
        m_b.e = std::move(e);
        m_b.label = label;
    }
    rebuild();
}

int MarkerErrorTable::tipRow() const {
    if (!m_a.e || tipEntry(m_a.e->correspondence) < 0) return -1;
    return static_cast<int>(m_a.e->correspondence.size());
}

void MarkerErrorTable::rebuild() {
    QStringList headers = {"marker", "s from tip (mm)", "at cursor (mm)", "mean (mm)", "max (mm)", "count"};
    if (m_b.e) {
        const QString l = m_b.label;
        headers << l + ": at cursor (mm)" << l + ": mean (mm)" << l + ": max (mm)" << l + ": count";
        for (int c = AtCursor; c < kColumns; ++c) headers[c] = m_a.label + ": " + headers[c];
    }
    m_table->clear();
    m_table->setColumnCount(static_cast<int>(headers.size()));
    m_table->setHorizontalHeaderLabels(headers);
    if (!m_a.e) {
        m_table->setRowCount(0);
        m_summary->setText(tr("No evaluation against markers."));
        m_cursor->clear();
        return;
    }
    const Correspondence& c = m_a.e->correspondence;
    const int tip = tipRow();
    m_table->setRowCount(static_cast<int>(c.size()) + (tip >= 0 ? 1 : 0));
    for (std::size_t k = 0; k < c.size(); ++k) {
        const int row = static_cast<int>(k);
        m_table->setItem(row, Name, cell(QString::fromStdString(c[k].name), false));
        m_table->setItem(row, SFromTip, cell(mm(c[k].sFromTipM * 1e3)));
    }
    if (tip >= 0) {
        const int e = tipEntry(c);
        m_table->setItem(tip, Name, cell(tr("tip (%1)").arg(QString::fromStdString(c[static_cast<std::size_t>(e)].name)), false));
        m_table->setItem(tip, SFromTip, cell(mm(c[static_cast<std::size_t>(e)].sFromTipM * 1e3)));
    }
    fillFigures(m_a, Mean);
    if (m_b.e) fillFigures(m_b, kColumns + 1);
    QString text = m_a.label + ": " + QString::fromStdString(ctr::ui::summaryText(m_a.e->summary));
    if (m_b.e) text += "\n" + m_b.label + ": " + QString::fromStdString(ctr::ui::summaryText(m_b.e->summary));
    m_summary->setText(text);
    m_table->resizeColumnsToContents();
    fillCursor();
}

/// Mean, max and count from `firstColumn` on, for every row (the entries, then the tip row).
void MarkerErrorTable::fillFigures(const Shown& s, int firstColumn) {
    const std::size_t rows = m_a.e->correspondence.size();
    for (std::size_t row = 0; row < rows; ++row) {
        const int k = s.entryOfRow.empty() ? static_cast<int>(row) : s.entryOfRow[row];
        const int r = static_cast<int>(row);
        if (k < 0) continue;
        const EntryFigures& f = s.entries[static_cast<std::size_t>(k)];
        m_table->setItem(r, firstColumn, cell(mm(f.mean_mm)));
        m_table->setItem(r, firstColumn + 1, cell(mm(f.max_mm)));
        m_table->setItem(r, firstColumn + 2, cell(QString::number(f.count)));
    }
    if (const int tip = tipRow(); tip >= 0) {
        const MarkerErrorSummary& m = s.e->summary;
        m_table->setItem(tip, firstColumn, cell(mm(m.mae_tip_mm)));
        m_table->setItem(tip, firstColumn + 1, cell(mm(m.max_tip_mm)));
        m_table->setItem(tip, firstColumn + 2, cell(QString::number(m.tip_count)));
    }
}

void MarkerErrorTable::setCursorTime(double t) {
    m_cursorT = t;
    if (m_a.e) fillCursor();
}

void MarkerErrorTable::fillCursor() {
    QString line = std::isfinite(m_cursorT) ? tr("t = %1 s").arg(m_cursorT, 0, 'f', 3) : tr("no cursor");
    const auto fill = [&](const Shown& s, int column) {
        const std::ptrdiff_t f = frameAtOrBefore(s.e->t, m_cursorT);
        const std::size_t rows = m_a.e->correspondence.size();
        const std::size_t entries = s.e->correspondence.size();
        for (std::size_t row = 0; row < rows; ++row) {
            const int k = s.entryOfRow.empty() ? static_cast<int>(row) : s.entryOfRow[row];
            const double v = (f < 0 || k < 0) ? std::numeric_limits<double>::quiet_NaN()
                                              : s.e->errors_m[static_cast<std::size_t>(f) * entries +
                                                              static_cast<std::size_t>(k)] * 1e3;
            m_table->setItem(static_cast<int>(row), column, cell(mm(v)));
        }
        const FrameError fe = f < 0 ? FrameError{0, std::numeric_limits<double>::quiet_NaN(),
                                                 std::numeric_limits<double>::quiet_NaN(),
                                                 std::numeric_limits<double>::quiet_NaN()}
                                    : s.e->frames[static_cast<std::size_t>(f)];
        if (const int tip = tipRow(); tip >= 0) m_table->setItem(tip, column, cell(mm(fe.tip_m * 1e3)));
        line += tr("; %1: ").arg(s.label);
        if (f < 0) {
            line += tr("no marker frame at or before the cursor");
        } else {
            line += tr("frame at %1 s, backbone mean %2 mm, tip %3 mm")
                        .arg(s.e->t[static_cast<std::size_t>(f)], 0, 'f', 3)
                        .arg(mm(fe.mean_m * 1e3), mm(fe.tip_m * 1e3));
        }
    };
    fill(m_a, AtCursor);
    if (m_b.e) fill(m_b, kColumns);
    m_cursor->setText(line);
}

QString MarkerErrorTable::summaryText() const { return m_summary->text(); }
QString MarkerErrorTable::cursorText() const { return m_cursor->text(); }

}  // namespace ctr::ui
