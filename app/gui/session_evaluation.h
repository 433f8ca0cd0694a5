#pragma once
/// The session review's evaluation against the tracked markers (issue 11: "A table in the GUI,
/// the error-vs-time plot"; "the error read-outs and the error-vs-time plot follow one shared
/// cursor"): a panel (the Markers dock) holding the MarkerErrorTable, the ErrorTimePlot and a
/// progress bar with Cancel. When a session with markers.csv is opened, it runs
/// session::evaluateSession with the session's own settings on a worker thread (never the GUI
/// thread; progress is read by a 10 Hz timer, the result handed over whole when the thread
/// ends), then fills the table and the plot. The shared cursor (setCursorTime: the timeline's
/// seeks and the replay's position) picks the newest marker frame at or before it from the
/// precomputed frames; a click on the plot asks for a seek (seekRequested). The Session menu
/// (menu()) opens the Markers dock, the Registration and Correspondence dialogs (a save
/// re-evaluates) and the re-estimation. GUI thread only.

#include <QPointer>
#include <QString>
#include <QTimer>
#include <QWidget>
#include <atomic>
#include <memory>

#include "ctr/reestimate.h"

class QLabel;
class QMenu;
class QProgressBar;
class QPushButton;
class QThread;

namespace ctr::ui {
class ErrorTimePlot;
class MarkerErrorTable;
}  // namespace ctr::ui

namespace ctr::gui {

class SessionEvaluationPanel : public QWidget {
    Q_OBJECT

public:
    explicit SessionEvaluationPanel(QWidget* parent = nullptr);
    /// Cancels a running evaluation and waits for its thread.
    ~SessionEvaluationPanel() override;

    /// The session under review (empty: none, the panel clears). A session with markers.csv is
    /// evaluated at once (evaluate()); one without shows why not.
    void setSession(const QString& dir);
    QString sessionDir() const { return m_dir; }
    /// (Re)evaluates the session with its own settings (session.json), in the background; a
    /// running evaluation is cancelled first.
    void evaluate();
    /// Stops the running evaluation at its next marker frame (the table keeps the last result).
    void cancel();
    bool isRunning() const { return m_thread != nullptr; }
    /// The shared cursor, s from the session's start.
    void setCursorTime(double t);

    std::shared_ptr<const session::SessionEvaluation> evaluation() const { return m_evaluation; }
    /// "evaluating ... 40 %", "120 marker frames, 0.56 s", "cancelled", or the error.
    QString statusText() const;
    ui::MarkerErrorTable* table() const { return m_table; }
    ui::ErrorTimePlot* plot() const { return m_plot; }
    QProgressBar* progressBar() const { return m_progress; }
    QPushButton* cancelButton() const { return m_cancel; }
    /// Session > Markers, Registration..., Correspondence..., Re-estimate... (the menu is the
    /// panel's child; the window adds it to its menu bar).
    QMenu* menu() const { return m_menu; }
    void openRegistration();
    void openCorrespondence();
    /// Session > Re-estimate...: the ReestimateDialog, then startComparison with its settings.
    void openReestimate();
    /// Re-estimates the session with `settings` on a worker thread: writeEstimates into
    /// <session>/reestimates/<label>.csv, then evaluateSession with the same settings; when
    /// done the table and the plot gain the second estimate's columns and series (named
    /// `label`), and comparisonBackboneAt() answers from the estimate set. Needs an evaluation
    /// running or done (the first estimate); a running run is cancelled first.
    void startComparison(const session::ReestimateSettings& settings, const QString& label);
    std::shared_ptr<const session::SessionEvaluation> comparison() const { return m_comparison; }
    QString comparisonLabel() const { return m_comparisonLabel; }
    QString comparisonPath() const { return m_comparisonPath; }
    /// The second estimate's backbone (B) at time t (the row at or before it): false without a
    /// comparison or a row with an estimate (EstimateSet::backboneAt).
    bool comparisonBackboneAt(double t, Backbone& out);

signals:
    /// An evaluation ended (done, cancelled or failed: statusText() says which).
    void evaluationFinished();
    /// The plot was clicked at time t (s): the window seeks the replay there.
    void seekRequested(double t);
    /// Session > Markers: the window shows the panel's dock.
    void showRequested();

private:
    struct Run;  // what the worker thread shares with the GUI thread
    void startRun(std::shared_ptr<Run> run, const QString& what);
    void onThreadFinished();
    void pollProgress();

    QString m_dir;
    std::shared_ptr<Run> m_run;
    QThread* m_thread = nullptr;
    QTimer m_poll;
    std::shared_ptr<const session::SessionEvaluation> m_evaluation, m_comparison;
    QString m_comparisonLabel, m_comparisonPath;
    std::unique_ptr<session::Session> m_comparisonSession;  ///< the estimate set reads through it
    std::unique_ptr<session::EstimateSet> m_comparisonSet;
    double m_cursorT;
    ui::MarkerErrorTable* m_table = nullptr;
    ui::ErrorTimePlot* m_plot = nullptr;
    QProgressBar* m_progress = nullptr;
    QPushButton* m_cancel = nullptr;
    QLabel* m_status = nullptr;
    QMenu* m_menu = nullptr;
};

}  // namespace ctr::gui
