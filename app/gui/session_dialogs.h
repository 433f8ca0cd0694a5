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

#include "ctr/reestimate.h"
#include "ctr/session.h"
#include "ctr/session_registration.h"

class QCheckBox;
class QComboBox;
class QLineEdit;
class QSpinBox;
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

/// Re-estimate (issue 11, "Re-estimate a session with other settings"): the model, scheme,
/// links, the filter (order, cutoff, off, zero-phase), the recorded tares on or off and the
/// range, starting from the session's own settings (settingsOf), and a label naming the
/// estimate set (<session>/reestimates/<label>.csv). The run itself is the Markers panel's.
class ReestimateDialog : public QDialog {
    Q_OBJECT

public:
    /// `base`: the session's settings; [t0, t1] the session's span, s.
    ReestimateDialog(const session::ReestimateSettings& base, double t0, double t1, QWidget* parent = nullptr);
    session::ReestimateSettings settings() const;
    /// A file-name-safe label ("algorithm1-midpoint2-50-zero-phase" by default).
    QString label() const;

    QComboBox* model() const { return m_model; }
    QComboBox* scheme() const { return m_scheme; }
    QSpinBox* links() const { return m_links; }
    QCheckBox* filterOn() const { return m_filterOn; }
    QSpinBox* filterOrder() const { return m_order; }
    QDoubleSpinBox* cutoffHz() const { return m_cutoff; }
    QCheckBox* zeroPhase() const { return m_zeroPhase; }
    QCheckBox* tares() const { return m_tares; }
    QLineEdit* labelEdit() const { return m_label; }

private:
    QString defaultLabel() const;

    session::ReestimateSettings m_base;
    QComboBox* m_model = nullptr;
    QComboBox* m_scheme = nullptr;
    QSpinBox* m_links = nullptr;
    QCheckBox* m_filterOn = nullptr;
    QSpinBox* m_order = nullptr;
    QDoubleSpinBox* m_cutoff = nullptr;
    QCheckBox* m_zeroPhase = nullptr;
    QCheckBox* m_tares = nullptr;
    QDoubleSpinBox* m_from = nullptr;
    QDoubleSpinBox* m_to = nullptr;
    QLineEdit* m_label = nullptr;
    bool m_labelEdited = false;
};

}  // namespace ctr::gui
