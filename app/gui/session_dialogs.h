#pragma once
/// The session review's marker dialogs (issue 11, "Markers"): the correspondence editor (each
/// marker's name and arc length from the tip, in mm; add, remove, the paper's default; checked
/// with checkCorrespondence; saved into session.json) and the registration dialog (X_WT from
/// the unloaded pose or from named fiducials over a time window, with the core's
/// session_registration.h; shows R_WT, t_WT and the residual per marker in mm, a refusal with
/// the core's reason; Save writes it into session.json). Both write session.json with
/// writeSessionJson (atomic). GUI thread only.

#include <QDialog>
#include <QString>
#include <optional>
#include <string>

#include "ctr/session.h"
#include "ctr/session_registration.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPushButton;
class QTableWidget;

namespace ctr::gui {

class CorrespondenceDialog : public QDialog {
    Q_OBJECT

public:
    /// Reads dir/session.json (throws SessionError naming it).
    explicit CorrespondenceDialog(const std::string& sessionDir, QWidget* parent = nullptr);

    /// Rows: name (text), s from tip (a spin box, mm).
    QTableWidget* table() const { return m_table; }
    void setCorrespondence(const Correspondence& c);
    /// The table as a correspondence (m), unchecked.
    Correspondence correspondence() const;
    void addRow();
    void removeRow(int row);
    /// Checks (checkCorrespondence) and writes session.json; false with errorText() when the
    /// table is refused or the file cannot be written (session.json is then unchanged).
    bool save();
    QString errorText() const;

private:
    std::string m_dir;
    QTableWidget* m_table = nullptr;
    QLabel* m_error = nullptr;
};

class RegistrationDialog : public QDialog {
    Q_OBJECT

public:
    /// Reads dir/session.json and dir/markers.csv (tolerant; throws SessionError / CsvError
    /// naming them). `configAt`: the configurations, for the unloaded method.
    RegistrationDialog(const std::string& sessionDir, session::ConfigurationAt configAt,
                       QWidget* parent = nullptr);

    void setMethod(session::RegistrationMethod m);
    /// The window, s from the session's start.
    void setWindow(double fromT, double toT);
    /// The fiducials' table: name, x, y, z in W (mm).
    void setFiducials(const std::vector<Fiducial>& fiducials);
    QTableWidget* fiducialTable() const { return m_fiducials; }
    /// Computes with the dialog's settings; false with errorText() (the core's reason) when
    /// refused. The result shows in resultText() and residualTable() (marker, residual in mm).
    bool compute();
    const std::optional<session::RegistrationOutcome>& outcome() const { return m_outcome; }
    QString resultText() const;
    QString errorText() const;
    QTableWidget* residualTable() const { return m_residuals; }
    /// Writes the computed registration into session.json; false with errorText() if none or
    /// the file cannot be written.
    bool save();

signals:
    void saved();

private:
    std::string m_dir;
    session::ConfigurationAt m_configAt;
    session::SessionInfo m_info;
    MarkerSeries m_series;
    std::optional<session::RegistrationOutcome> m_outcome;
    QComboBox* m_method = nullptr;
    QDoubleSpinBox* m_from = nullptr;
    QDoubleSpinBox* m_to = nullptr;
    QTableWidget* m_fiducials = nullptr;
    QTableWidget* m_residuals = nullptr;
    QLabel* m_result = nullptr;
    QLabel* m_error = nullptr;
    QPushButton* m_save = nullptr;
};

}  // namespace ctr::gui
