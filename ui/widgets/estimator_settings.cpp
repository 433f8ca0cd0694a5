#include "widgets/estimator_settings.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QPushButton>
#include <QSignalBlocker>
#include <QSpinBox>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <string>

namespace ctr::ui {

EstimatorSettingsWidget::EstimatorSettingsWidget(QWidget* parent) : QWidget(parent) {
    auto* estimator = new QGroupBox(tr("Shape estimator"), this);
    auto* form = new QFormLayout(estimator);

    m_model = new QComboBox(estimator);
    m_model->setObjectName("modelCombo");
    m_model->addItem(tr("Algorithm 1"), static_cast<int>(EstimatorModel::Algorithm1));
    m_model->addItem(tr("Cosserat (inverse)"), static_cast<int>(EstimatorModel::Cosserat));
    m_model->addItem(tr("both"), static_cast<int>(EstimatorModel::Both));
    m_model->setToolTip(
        tr("Algorithm 1 runs at the sensor rate; the inverse Cosserat model is a "
           "slower second estimate"));
    form->addRow(tr("Model:"), m_model);

    m_scheme = new QComboBox(estimator);
    m_scheme->setObjectName("schemeCombo");
    const struct {
        Scheme scheme;
        const char* tip;
    } schemes[] = {
        {Scheme::Paper, "The paper's Algorithm 1: turn, then step (first order in the link)"},
        {Scheme::Midpoint, "Step along the half-turned axis (second order in the pre-curvature)"},
        {Scheme::Midpoint2,
         "The default: midpoint moment and one rotation per link (second order in any plane, "
         "about 1.5 x the cost)"},
    };
    for (const auto& s : schemes) {
        m_scheme->addItem(QString::fromLatin1(toString(s.scheme)),
                          QString::fromLatin1(toString(s.scheme)));
        m_scheme->setItemData(m_scheme->count() - 1, tr(s.tip), Qt::ToolTipRole);
    }
    form->addRow(tr("Scheme:"), m_scheme);

    m_links = new QSpinBox(estimator);
    m_links->setObjectName("linksSpin");
    m_links->setRange(kMinLinks, kMaxLinks);
    m_links->setKeyboardTracking(false);
    m_links->setToolTip(tr("Links n_j per segment; the cost grows linearly with it"));
    form->addRow(tr("Links per segment:"), m_links);

    m_gravity = new QCheckBox(tr("include the tubes' weight"), estimator);
    m_gravity->setObjectName("gravityCheck");
    form->addRow(tr("Gravity:"), m_gravity);

    m_filter = new QGroupBox(tr("Butterworth low-pass on the wrench"), this);
    m_filter->setObjectName("filterGroup");
    m_filter->setCheckable(true);
    auto* filterForm = new QFormLayout(m_filter);
    m_order = new QSpinBox(m_filter);
    m_order->setObjectName("orderSpin");
    m_order->setRange(kMinOrder, kMaxOrder);
    m_order->setKeyboardTracking(false);
    filterForm->addRow(tr("Order:"), m_order);
    m_cutoff = new QDoubleSpinBox(m_filter);
    m_cutoff->setObjectName("cutoffSpin");
    m_cutoff->setRange(kMinCutoffHz, kDefaultMaxCutoffHz);
    m_cutoff->setDecimals(1);
    m_cutoff->setSuffix(QStringLiteral(" Hz"));
    m_cutoff->setKeyboardTracking(false);
    m_cutoff->setToolTip(tr("-3 dB frequency; must be below half the sample rate"));
    filterForm->addRow(tr("Cutoff:"), m_cutoff);

    auto* tare = new QPushButton(tr("Tare sensor"), this);
    tare->setObjectName("tareButton");
    tare->setToolTip(tr("Take the current reading as the sensor's zero (robot unloaded)"));
    connect(tare, &QPushButton::clicked, this, &EstimatorSettingsWidget::tareRequested);

    auto* layout = new QVBoxLayout(this);
    layout->addWidget(estimator);
    layout->addWidget(m_filter);
    layout->addWidget(tare);
    layout->addStretch(1);

    setSettings(EstimatorSettings{});

    connect(m_model, &QComboBox::currentIndexChanged, this, &EstimatorSettingsWidget::changed);
    connect(m_scheme, &QComboBox::currentIndexChanged, this, &EstimatorSettingsWidget::changed);
    connect(m_links, &QSpinBox::valueChanged, this, &EstimatorSettingsWidget::changed);
    connect(m_gravity, &QCheckBox::toggled, this, &EstimatorSettingsWidget::changed);
    connect(m_filter, &QGroupBox::toggled, this, &EstimatorSettingsWidget::changed);
    connect(m_order, &QSpinBox::valueChanged, this, &EstimatorSettingsWidget::changed);
    connect(m_cutoff, &QDoubleSpinBox::valueChanged, this, &EstimatorSettingsWidget::changed);
}

void EstimatorSettingsWidget::setSettings(const EstimatorSettings& s) {
    m_filling = true;
    m_model->setCurrentIndex(std::max(0, m_model->findData(static_cast<int>(s.model))));
    m_scheme->setCurrentIndex(
        std::max(0, m_scheme->findData(QString::fromLatin1(toString(s.estimator.scheme)))));
    m_links->setValue(s.estimator.linksPerSegment);
    m_gravity->setChecked(s.estimator.gravity);
    m_filter->setChecked(s.filterOn);
    m_order->setValue(s.filterOrder);
    if (std::isfinite(s.filterCutoffHz)) m_cutoff->setValue(s.filterCutoffHz);
    m_filling = false;
}

EstimatorSettings EstimatorSettingsWidget::settings() const {
    EstimatorSettings s;
    s.model = static_cast<EstimatorModel>(m_model->currentData().toInt());
    Scheme scheme = s.estimator.scheme;  // the default, midpoint2, for an unknown name
    if (parseScheme(m_scheme->currentData().toString().toStdString(), scheme))
        s.estimator.scheme = scheme;
    s.estimator.linksPerSegment = m_links->value();
    s.estimator.gravity = m_gravity->isChecked();
    s.filterOn = m_filter->isChecked();
    s.filterOrder = m_order->value();
    s.filterCutoffHz = m_cutoff->value();
    return s;
}

void EstimatorSettingsWidget::setSampleRateHz(double sampleRateHz) {
    if (!(sampleRateHz > 2 * kMinCutoffHz) || !std::isfinite(sampleRateHz)) return;
    // One display step (0.1 Hz) below Nyquist: ButterworthDesign needs cutoff < fs / 2.
    const double maxCutoff = std::floor(sampleRateHz / 2 * 10 - 1) / 10;
    const double before = m_cutoff->value();
    {
        const QSignalBlocker block(m_cutoff);
        m_cutoff->setMaximum(std::max(kMinCutoffHz, maxCutoff));
    }
    if (m_cutoff->value() != before) changed();
}

void EstimatorSettingsWidget::changed() {
    if (!m_filling) emit settingsChanged(settings());
}

}  // namespace ctr::ui
