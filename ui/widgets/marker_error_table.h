#pragma once
/// The marker error table of a session review (issue 11, "A table in the GUI"): one row per
/// correspondence entry (name, s from the tip, the error at the shared cursor, the session's
/// mean and max, how many errors), then a tip row (the tip marker's figures, Table 5's "tip"),
/// and below them the Table 5 summary line (mean, std and max along the backbone and at the
/// tip, named "mean", never "MAE" alone). Every figure in mm. A second evaluation (a
/// re-estimate with other settings) adds its own error columns beside the first, matched by
/// marker name. GUI thread only; the figures come from common/marker_error_figures.h.

#include <QString>
#include <QWidget>
#include <memory>
#include <vector>

#include "common/marker_error_figures.h"
#include "ctr/reestimate.h"

class QLabel;
class QTableWidget;

namespace ctr::ui {

class MarkerErrorTable : public QWidget {
    Q_OBJECT

public:
    /// The columns of one evaluation; a comparison repeats AtCursor..Count after them.
    enum Column { Name = 0, SFromTip, AtCursor, Mean, Max, Count, kColumns };
    static constexpr int kComparisonColumns = 4;  ///< at cursor, mean, max, count

    explicit MarkerErrorTable(QWidget* parent = nullptr);
    ~MarkerErrorTable() override;

    /// Shows an evaluation (`label` names it in the headers and the summary, e.g. "recorded").
    /// Keeps the comparison only if it still matches by name; null clears the table.
    void setEvaluation(std::shared_ptr<const session::SessionEvaluation> e, const QString& label);
    /// A second evaluation, shown in its own columns; null removes them.
    void setComparison(std::shared_ptr<const session::SessionEvaluation> e, const QString& label);
    /// The shared cursor (s): the "at cursor" cells show the newest marker frame at or before it.
    void setCursorTime(double t);
    double cursorTime() const { return m_cursorT; }

    /// The rows: one per correspondence entry, then the tip row (tipRow(), -1 without a tip).
    QTableWidget* table() const { return m_table; }
    int tipRow() const;
    /// The Table 5 line(s), one per evaluation.
    QString summaryText() const;
    /// The cursor line: "t = 1.234 s, frame at 1.200 s: backbone mean 2.1 mm, tip 3.0 mm".
    QString cursorText() const;

private:
    struct Shown {
        std::shared_ptr<const session::SessionEvaluation> e;
        QString label;
        std::vector<EntryFigures> entries;
        std::vector<int> entryOfRow;  ///< per row of the first evaluation: this one's entry or -1
    };
    void rebuild();
    void fillCursor();
    void fillFigures(const Shown& s, int firstColumn);

    QTableWidget* m_table = nullptr;
    QLabel* m_summary = nullptr;
    QLabel* m_cursor = nullptr;
    Shown m_a, m_b;
    double m_cursorT;
};

}  // namespace ctr::ui
