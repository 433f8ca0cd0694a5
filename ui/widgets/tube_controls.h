#pragma once
/// Set-point controls for the tubes: per tube a row with its name, colour, rotation alpha (deg)
/// and translation beta (mm), each a slider and a spin box, plus the drive's actual position.
/// Every change is checked with ctr::checkConfiguration before it leaves the widget: an
/// invalid configuration is never requested (CONVENTIONS.md, "Tubes and configuration").

#include <QColor>
#include <QString>
#include <QVector>
#include <QWidget>

#include "ctr/configuration.h"
#include "ctr/robot.h"
#include "widgets/metatypes.h"

class QDoubleSpinBox;
class QGridLayout;
class QLabel;
class QSlider;

namespace ctr::ui {

class TubeControls : public QWidget {
    Q_OBJECT

public:
    /// Resolution of the sliders: 0.1 deg and 0.1 mm per step (the spin boxes take 0.01).
    static constexpr int kSliderStepsPerUnit = 10;

    explicit TubeControls(QWidget* parent = nullptr);

    /// One row per tube; beta ranges become [-L_i, 0]. The set-points go home (all alpha = 0,
    /// beta = 0) and the actual positions are forgotten. Emits nothing.
    void setRobot(const ctr::Robot& robot);
    const ctr::Robot& robot() const { return m_robot; }

    /// Swatch colours, tube i gets colors[i] (missing ones: the chart palette).
    void setTubeColors(const QVector<QColor>& colors);

    /// Shows q (rad, m) as the set-points, without emitting configurationRequested (the caller
    /// already knows it). Angles are shown wrapped to [-180, 180] deg; configuration() returns q
    /// unchanged. Returns false and changes nothing if q's tube count is not the robot's.
    bool setConfiguration(const ctr::Configuration& q);
    /// The current set-points (rad, m): the last valid configuration.
    ctr::Configuration configuration() const { return m_config; }

    /// The drive's reported positions (rad, m), shown next to the set-points while connected.
    void setActualConfiguration(const ctr::Configuration& q);
    void setDriveConnected(bool connected);
    bool isDriveConnected() const { return m_driveConnected; }

signals:
    /// The user changed a set-point and the new configuration is valid (rad, m).
    void configurationRequested(const ctr::Configuration& q);
    /// The user's change was invalid and was undone; `reason` is ctr::describe's message (it
    /// names the tube and the violated rule).
    void configurationRefused(const QString& reason);

private:
    struct Row {
        QLabel* swatch = nullptr;
        QLabel* name = nullptr;
        QSlider* alphaSlider = nullptr;
        QDoubleSpinBox* alphaSpin = nullptr;
        QSlider* betaSlider = nullptr;
        QDoubleSpinBox* betaSpin = nullptr;
        QLabel* actual = nullptr;
    };

    void rebuildRows();
    void requestChange(int tube, bool alpha, double value);
    void showSetpoints();
    void showActual();
    void showColors();

    ctr::Robot m_robot;
    ctr::Configuration m_config;
    ctr::Configuration m_actual;
    bool m_haveActual = false;
    bool m_driveConnected = false;
    QVector<QColor> m_colors;

    QWidget* m_rowsWidget = nullptr;
    QVector<Row> m_rows;
};

}  // namespace ctr::ui
