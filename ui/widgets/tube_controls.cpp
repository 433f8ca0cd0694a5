#include "widgets/tube_controls.h"

#include <QDoubleSpinBox>
#include <QGridLayout>
#include <QLabel>
#include <QSignalBlocker>
#include <QSlider>
#include <QVBoxLayout>
#include <QtMath>
#include <cmath>

#include "chart/chart_painter.h"

namespace ctr::ui {

namespace {

constexpr double kMmPerM = 1e3;

/// Wraps an angle to [-180, 180] deg for display.
double wrapDeg(double deg) {
    return std::remainder(deg, 360.0);
}

int sliderPosition(double value) {
    return static_cast<int>(std::lround(value * TubeControls::kSliderStepsPerUnit));
}

}  // namespace

TubeControls::TubeControls(QWidget* parent) : QWidget(parent) {
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    rebuildRows();
}

void TubeControls::setRobot(const Robot& robot) {
    m_robot = robot;
    m_config = Configuration::home(robot.tubeCount());
    m_haveActual = false;
    rebuildRows();
}

void TubeControls::setTubeColors(const QVector<QColor>& colors) {
    m_colors = colors;
    showColors();
}

bool TubeControls::setConfiguration(const Configuration& q) {
    if (q.tubeCount != m_robot.tubeCount()) return false;
    m_config = q;
    showSetpoints();
    return true;
}

void TubeControls::setActualConfiguration(const Configuration& q) {
    // Called every frame: only a change touches the labels (each new text relayouts the dock).
    if (m_haveActual && q.tubeCount == m_actual.tubeCount && q.alpha == m_actual.alpha &&
        q.beta == m_actual.beta)
        return;
    m_actual = q;
    m_haveActual = true;
    showActual();
}

void TubeControls::setDriveConnected(bool connected) {
    m_driveConnected = connected;
    showActual();
}

void TubeControls::rebuildRows() {
    delete m_rowsWidget;
    m_rows.clear();
    m_rowsWidget = new QWidget(this);
    layout()->addWidget(m_rowsWidget);
    auto* grid = new QGridLayout(m_rowsWidget);
    grid->setContentsMargins(4, 4, 4, 4);
    grid->setHorizontalSpacing(8);

    const int n = m_robot.tubeCount();
    if (n == 0) {
        grid->addWidget(new QLabel(tr("No robot loaded."), m_rowsWidget), 0, 0);
        return;
    }
    auto header = [&](int column, const QString& text, int span = 1) {
        auto* label = new QLabel(QStringLiteral("<b>%1</b>").arg(text), m_rowsWidget);
        grid->addWidget(label, 0, column, 1, span);
    };
    header(0, tr("tube"), 2);
    header(2, tr("rotation α (°)"), 2);
    header(4, tr("translation β (mm)"), 2);
    header(6, tr("drive"));

    for (int i = 0; i < n; ++i) {
        const Tube& tube = m_robot.tubes[static_cast<std::size_t>(i)];
        const double lengthMm = tube.length() * kMmPerM;
        Row row;
        const int r = i + 1;

        row.swatch = new QLabel(m_rowsWidget);
        row.swatch->setFixedSize(14, 14);
        grid->addWidget(row.swatch, r, 0);

        const QString name =
            tube.name.empty() ? tr("tube %1").arg(i + 1) : QString::fromStdString(tube.name);
        row.name = new QLabel(QStringLiteral("%1 %2").arg(i + 1).arg(name), m_rowsWidget);
        row.name->setToolTip(
            tr("Tube %1 (1 = innermost), length %2 mm").arg(i + 1).arg(lengthMm, 0, 'f', 1));
        grid->addWidget(row.name, r, 1);

        row.alphaSlider = new QSlider(Qt::Horizontal, m_rowsWidget);
        row.alphaSlider->setObjectName(QStringLiteral("alphaSlider_%1").arg(i));
        row.alphaSlider->setRange(-180 * kSliderStepsPerUnit, 180 * kSliderStepsPerUnit);
        row.alphaSlider->setPageStep(15 * kSliderStepsPerUnit);
        row.alphaSlider->setMinimumWidth(120);
        grid->addWidget(row.alphaSlider, r, 2);

        row.alphaSpin = new QDoubleSpinBox(m_rowsWidget);
        row.alphaSpin->setObjectName(QStringLiteral("alphaSpin_%1").arg(i));
        row.alphaSpin->setRange(-180.0, 180.0);
        row.alphaSpin->setDecimals(2);
        row.alphaSpin->setSingleStep(1.0);
        row.alphaSpin->setSuffix(QStringLiteral(" °"));
        // -180 and 180 are the same rotation: stepping past one end continues at the other.
        row.alphaSpin->setWrapping(true);
        // Only finished edits (Enter, focus out, arrows) count: a half-typed number must not be
        // requested, or refused, on the way.
        row.alphaSpin->setKeyboardTracking(false);
        row.alphaSpin->setToolTip(tr("Rotation of tube %1's base about +z, degrees").arg(i + 1));
        grid->addWidget(row.alphaSpin, r, 3);

        row.betaSlider = new QSlider(Qt::Horizontal, m_rowsWidget);
        row.betaSlider->setObjectName(QStringLiteral("betaSlider_%1").arg(i));
        row.betaSlider->setRange(-sliderPosition(lengthMm), 0);
        row.betaSlider->setPageStep(10 * kSliderStepsPerUnit);
        row.betaSlider->setMinimumWidth(120);
        grid->addWidget(row.betaSlider, r, 4);

        row.betaSpin = new QDoubleSpinBox(m_rowsWidget);
        row.betaSpin->setObjectName(QStringLiteral("betaSpin_%1").arg(i));
        row.betaSpin->setRange(-lengthMm, 0.0);
        row.betaSpin->setDecimals(2);
        row.betaSpin->setSingleStep(0.5);
        row.betaSpin->setSuffix(QStringLiteral(" mm"));
        row.betaSpin->setKeyboardTracking(false);
        row.betaSpin->setToolTip(
            tr("Translation of tube %1: 0 = fully extended, -%2 mm = fully retracted")
                .arg(i + 1)
                .arg(lengthMm, 0, 'f', 1));
        grid->addWidget(row.betaSpin, r, 5);

        row.actual = new QLabel(m_rowsWidget);
        row.actual->setObjectName(QStringLiteral("actual_%1").arg(i));
        row.actual->setMinimumWidth(row.actual->fontMetrics().horizontalAdvance(
            QStringLiteral("actual: -180.0° / -000.0 mm")));
        grid->addWidget(row.actual, r, 6);

        connect(row.alphaSpin, &QDoubleSpinBox::valueChanged, this,
                [this, i](double deg) { requestChange(i, true, deg); });
        connect(row.betaSpin, &QDoubleSpinBox::valueChanged, this,
                [this, i](double mm) { requestChange(i, false, mm); });
        // A slider drives its spin box, which does the checking; the spin box's value then
        // moves the slider back (blocked) so the two never disagree.
        QDoubleSpinBox* alphaSpin = row.alphaSpin;
        QDoubleSpinBox* betaSpin = row.betaSpin;
        connect(row.alphaSlider, &QSlider::valueChanged, alphaSpin, [alphaSpin](int v) {
            alphaSpin->setValue(static_cast<double>(v) / kSliderStepsPerUnit);
        });
        connect(row.betaSlider, &QSlider::valueChanged, betaSpin, [betaSpin](int v) {
            betaSpin->setValue(static_cast<double>(v) / kSliderStepsPerUnit);
        });
        m_rows.push_back(row);
    }
    grid->setColumnStretch(2, 1);
    grid->setColumnStretch(4, 1);
    grid->setRowStretch(n + 1, 1);
    showColors();
    showSetpoints();
    showActual();
}

void TubeControls::requestChange(int tube, bool alpha, double value) {
    Configuration q = m_config;
    if (alpha) {
        q.alpha[static_cast<std::size_t>(tube)] = qDegreesToRadians(value);
    } else {
        q.beta[static_cast<std::size_t>(tube)] = value / kMmPerM;
    }
    const ConfigCheck check = checkConfiguration(m_robot, q);
    if (!check.ok()) {
        const QString reason = QString::fromStdString(describe(check, m_robot, q));
        showSetpoints();  // back to the last valid values
        emit configurationRefused(reason);
        return;
    }
    m_config = q;
    const Row& row = m_rows[tube];
    const QSignalBlocker blockSlider(alpha ? row.alphaSlider : row.betaSlider);
    (alpha ? row.alphaSlider : row.betaSlider)->setValue(sliderPosition(value));
    emit configurationRequested(q);
}

void TubeControls::showSetpoints() {
    for (int i = 0; i < m_rows.size(); ++i) {
        const Row& row = m_rows[i];
        const auto k = static_cast<std::size_t>(i);
        const double deg = wrapDeg(qRadiansToDegrees(m_config.alpha[k]));
        const double mm = m_config.beta[k] * kMmPerM;
        const QSignalBlocker b1(row.alphaSpin), b2(row.alphaSlider), b3(row.betaSpin),
            b4(row.betaSlider);
        row.alphaSpin->setValue(deg);
        row.alphaSlider->setValue(sliderPosition(deg));
        row.betaSpin->setValue(mm);
        row.betaSlider->setValue(sliderPosition(mm));
    }
}

void TubeControls::showActual() {
    for (int i = 0; i < m_rows.size(); ++i) {
        QLabel* label = m_rows[i].actual;
        const auto k = static_cast<std::size_t>(i);
        if (!m_driveConnected) {
            label->setText(tr("no drive"));
            label->setStyleSheet(QStringLiteral("color: gray"));
        } else if (!m_haveActual || m_actual.tubeCount != m_robot.tubeCount()) {
            label->setText(tr("actual: -"));
            label->setStyleSheet(QString());
        } else {
            label->setText(tr("actual: %1° / %2 mm")
                               .arg(wrapDeg(qRadiansToDegrees(m_actual.alpha[k])), 0, 'f', 1)
                               .arg(m_actual.beta[k] * kMmPerM, 0, 'f', 1));
            label->setStyleSheet(QString());
        }
    }
}

void TubeControls::showColors() {
    for (int i = 0; i < m_rows.size(); ++i) {
        const QColor c = i < m_colors.size() ? m_colors[i] : seriesColor(i);
        m_rows[i].swatch->setStyleSheet(
            QStringLiteral("background-color: %1; border: 1px solid #444;").arg(c.name()));
    }
}

}  // namespace ctr::ui
