#include "session_dialogs.h"

#include <QCheckBox>
#include <QComboBox>
#include <QLineEdit>
#include <QRegularExpression>
#include <QSpinBox>
#include <QDialogButtonBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QVBoxLayout>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "ctr/markers.h"

namespace ctr::gui {

namespace {

QDoubleSpinBox* mmBox(double valueMm, double lo, double hi, QWidget* parent) {
    auto* b = new QDoubleSpinBox(parent);
    b->setRange(lo, hi);
    b->setDecimals(4);
    b->setSuffix(" mm");
    b->setValue(valueMm);
    return b;
}

double mmAt(const QTableWidget* t, int row, int col) {
    const auto* b = qobject_cast<const QDoubleSpinBox*>(t->cellWidget(row, col));
    return b ? b->value() : std::nan("");
}

std::string textAt(const QTableWidget* t, int row, int col) {
    const QTableWidgetItem* it = t->item(row, col);
    return it ? it->text().trimmed().toStdString() : std::string();
}

QLabel* errorLabel(QWidget* parent) {
    auto* l = new QLabel(parent);
    l->setWordWrap(true);
    l->setStyleSheet("color: #b00020");
    l->setTextInteractionFlags(Qt::TextSelectableByMouse);
    return l;
}

}  // namespace

// ---- CorrespondenceDialog ------------------------------------------------------------------

CorrespondenceDialog::CorrespondenceDialog(const std::string& sessionDir, QWidget* parent)
    : QDialog(parent), m_dir(sessionDir) {
    setWindowTitle(tr("Marker correspondence"));
    auto* layout = new QVBoxLayout(this);
    layout->addWidget(new QLabel(tr("Each marker's name (as in markers.csv) and its arc length from the tip."), this));
    m_table = new QTableWidget(0, 2, this);
    m_table->setHorizontalHeaderLabels({tr("marker"), tr("s from tip (mm)")});
    m_table->horizontalHeader()->setStretchLastSection(true);
    layout->addWidget(m_table, 1);
    auto* buttons = new QHBoxLayout;
    auto* add = new QPushButton(tr("Add"), this);
    auto* remove = new QPushButton(tr("Remove"), this);
    auto* paper = new QPushButton(tr("Paper's 15 markers, 5 mm apart"), this);
    buttons->addWidget(add);
    buttons->addWidget(remove);
    buttons->addWidget(paper);
    buttons->addStretch(1);
    layout->addLayout(buttons);
    m_error = errorLabel(this);
    layout->addWidget(m_error);
    auto* box = new QDialogButtonBox(QDialogButtonBox::Save | QDialogButtonBox::Cancel, this);
    layout->addWidget(box);
    connect(add, &QPushButton::clicked, this, &CorrespondenceDialog::addRow);
    connect(remove, &QPushButton::clicked, this, [this] { removeRow(m_table->currentRow()); });
    connect(paper, &QPushButton::clicked, this, [this] { setCorrespondence(defaultCorrespondence()); });
    connect(box, &QDialogButtonBox::accepted, this, [this] {
        if (save()) accept();
    });
    connect(box, &QDialogButtonBox::rejected, this, &QDialog::reject);
    setCorrespondence(session::correspondenceOf(session::readSessionJson(m_dir)));
}

void CorrespondenceDialog::setCorrespondence(const Correspondence& c) {
    m_table->setRowCount(0);
    for (const MarkerCorrespondence& m : c) {
        const int row = m_table->rowCount();
        m_table->insertRow(row);
        m_table->setItem(row, 0, new QTableWidgetItem(QString::fromStdString(m.name)));
        m_table->setCellWidget(row, 1, mmBox(m.sFromTipM * 1e3, 0, 1e5, m_table));
    }
}

Correspondence CorrespondenceDialog::correspondence() const {
    Correspondence c;
    for (int row = 0; row < m_table->rowCount(); ++row) c.push_back({textAt(m_table, row, 0), mmAt(m_table, row, 1) * 1e-3});
    return c;
}

void CorrespondenceDialog::addRow() {
    // After the last marker, 5 mm further from the tip (the paper's spacing), a new name.
    const Correspondence c = correspondence();
    double s = 0;
    for (const MarkerCorrespondence& m : c) s = std::max(s, m.sFromTipM + 0.005);
    int n = m_table->rowCount() + 1;
    const auto taken = [&](const std::string& name) {
        for (const MarkerCorrespondence& m : c)
            if (m.name == name) return true;
        return false;
    };
    while (taken("m" + std::to_string(n))) ++n;
    const int row = m_table->rowCount();
    m_table->insertRow(row);
    m_table->setItem(row, 0, new QTableWidgetItem(QString("m%1").arg(n)));
    m_table->setCellWidget(row, 1, mmBox(s * 1e3, 0, 1e5, m_table));
}

void CorrespondenceDialog::removeRow(int row) {
    if (row >= 0 && row < m_table->rowCount()) m_table->removeRow(row);
}

bool CorrespondenceDialog::save() {
    try {
        const Correspondence c = correspondence();
        if (c.empty()) throw std::invalid_argument("the correspondence has no marker");
        checkCorrespondence(c);
        session::SessionInfo info = session::readSessionJson(m_dir);
        info.correspondence.assign(c.begin(), c.end());
        session::writeSessionJson(m_dir, info);
    } catch (const std::exception& e) {
        m_error->setText(QString::fromStdString(e.what()));
        return false;
    }
    m_error->clear();
    return true;
}

QString CorrespondenceDialog::errorText() const { return m_error->text(); }

// ---- RegistrationDialog --------------------------------------------------------------------

namespace {

/// The session's markers.csv through its index (built in memory if incomplete): the dialog
/// reads its window only, never the whole file.
std::unique_ptr<session::MarkerStream> openMarkers(const std::string& dir) {
    auto markers = std::make_unique<session::MarkerStream>(dir + "/" + session::kMarkersCsv);
    if (!markers->rows().indexComplete()) markers->rows().extendIndex({}, false);
    if (markers->names().empty() && markers->rows().blockCount() > 0) markers->readFrames(0);
    return markers;
}

}  // namespace

RegistrationDialog::RegistrationDialog(const std::string& sessionDir, session::ConfigurationAt configAt,
                                       QWidget* parent)
    : QDialog(parent), m_dir(sessionDir), m_configAt(std::move(configAt)) {
    setWindowTitle(tr("Registration of the tracker frame"));
    m_info = session::readSessionJson(m_dir);
    // The markers' names and time span from the index and the first block; the frames of the
    // window are read when computing.
    const std::unique_ptr<session::MarkerStream> markers = openMarkers(m_dir);
    m_series = MarkerSeries{};
    m_series.names = markers->names();

    auto* layout = new QVBoxLayout(this);
    auto* form = new QFormLayout;
    m_method = new QComboBox(this);
    m_method->addItem(tr("unloaded pose (robot file)"), int(session::RegistrationMethod::Unloaded));
    m_method->addItem(tr("named fiducials"), int(session::RegistrationMethod::Fiducials));
    form->addRow(tr("Method"), m_method);
    const double t0 = markers->rows().blockCount() ? markers->rows().firstT() : 0.0;
    const double t1 = markers->rows().blockCount() ? markers->rows().lastT() : 0.0;
    auto timeBox = [this](double v) {
        auto* b = new QDoubleSpinBox(this);
        b->setRange(-1e7, 1e7);
        b->setDecimals(3);
        b->setSuffix(" s");
        b->setValue(v);
        return b;
    };
    m_from = timeBox(t0);
    m_to = timeBox(t1);
    auto* window = new QHBoxLayout;
    window->addWidget(m_from);
    window->addWidget(new QLabel(tr("to"), this));
    window->addWidget(m_to);
    form->addRow(tr("Window"), window);
    layout->addLayout(form);

    m_fiducials = new QTableWidget(0, 4, this);
    m_fiducials->setHorizontalHeaderLabels({tr("marker"), tr("x_W (mm)"), tr("y_W (mm)"), tr("z_W (mm)")});
    m_fiducials->setVisible(false);
    layout->addWidget(m_fiducials, 1);
    connect(m_method, &QComboBox::currentIndexChanged, this, [this] {
        m_fiducials->setVisible(m_method->currentData().toInt() == int(session::RegistrationMethod::Fiducials));
    });

    auto* computeButton = new QPushButton(tr("Compute"), this);
    layout->addWidget(computeButton);
    m_result = new QLabel(this);
    m_result->setTextInteractionFlags(Qt::TextSelectableByMouse);
    m_result->setFont(QFont("monospace"));
    layout->addWidget(m_result);
    m_residuals = new QTableWidget(0, 2, this);
    m_residuals->setHorizontalHeaderLabels({tr("marker"), tr("residual (mm)")});
    m_residuals->setEditTriggers(QAbstractItemView::NoEditTriggers);
    layout->addWidget(m_residuals, 1);
    m_error = errorLabel(this);
    layout->addWidget(m_error);
    auto* box = new QDialogButtonBox(QDialogButtonBox::Save | QDialogButtonBox::Close, this);
    m_save = box->button(QDialogButtonBox::Save);
    m_save->setEnabled(false);
    layout->addWidget(box);
    connect(computeButton, &QPushButton::clicked, this, &RegistrationDialog::compute);
    connect(box, &QDialogButtonBox::accepted, this, [this] {
        if (save()) accept();
    });
    connect(box, &QDialogButtonBox::rejected, this, &QDialog::reject);

    // The fiducials' names: the markers'. Positions from session.json's markers.fiducials
    // where it names the marker (what `register --method fiducials` reads), else to be typed;
    // with any of them known, the method starts on fiducials and the window on the session's
    // last registration.
    std::vector<Fiducial> names;
    bool anyKnown = false;
    for (const std::string& n : m_series.names) {
        Fiducial f{n, Vec3(std::nan(""), 0, 0)};
        for (const Fiducial& known : m_info.fiducials)
            if (known.name == n) {
                f.p_W = known.p_W;
                anyKnown = true;
            }
        names.push_back(f);
    }
    setFiducials(names);
    if (anyKnown) setMethod(session::RegistrationMethod::Fiducials);
    if (m_info.registration && m_info.registration->toT > m_info.registration->fromT)
        setWindow(m_info.registration->fromT, m_info.registration->toT);
}

void RegistrationDialog::setMethod(session::RegistrationMethod m) {
    m_method->setCurrentIndex(m_method->findData(int(m)));
}

void RegistrationDialog::setWindow(double fromT, double toT) {
    m_from->setValue(fromT);
    m_to->setValue(toT);
}

void RegistrationDialog::setFiducials(const std::vector<Fiducial>& fiducials) {
    m_fiducials->setRowCount(0);
    for (const Fiducial& f : fiducials) {
        const int row = m_fiducials->rowCount();
        m_fiducials->insertRow(row);
        m_fiducials->setItem(row, 0, new QTableWidgetItem(QString::fromStdString(f.name)));
        for (int a = 0; a < 3; ++a) {
            // An unknown position (NaN) shows as an empty "special value": the row is skipped.
            QDoubleSpinBox* b = mmBox(0, -1e6, 1e6, m_fiducials);
            b->setSpecialValueText(tr("unknown"));
            b->setMinimum(-1e6 - 1);
            b->setValue(std::isfinite(f.p_W[a]) ? f.p_W[a] * 1e3 : b->minimum());
            m_fiducials->setCellWidget(row, 1 + a, b);
        }
    }
}

bool RegistrationDialog::compute() {
    m_outcome.reset();
    m_save->setEnabled(false);
    m_residuals->setRowCount(0);
    m_result->clear();
    try {
        session::RegistrationRequest r;
        r.method = static_cast<session::RegistrationMethod>(m_method->currentData().toInt());
        r.fromT = m_from->value();
        r.toT = m_to->value();
        for (int row = 0; row < m_fiducials->rowCount(); ++row) {
            Fiducial f{textAt(m_fiducials, row, 0), Vec3::Zero()};
            bool known = !f.name.empty();
            for (int a = 0; a < 3; ++a) {
                const auto* b = qobject_cast<const QDoubleSpinBox*>(m_fiducials->cellWidget(row, 1 + a));
                known = known && b && b->value() > b->minimum();
                if (b) f.p_W[a] = b->value() * 1e-3;
            }
            if (known) r.fiducials.push_back(f);
        }
        m_series = openMarkers(m_dir)->readRange(r.fromT, r.toT);  // the window only
        m_outcome = session::registerMarkers(m_info.robot, m_series, session::correspondenceOf(m_info), r,
                                             m_configAt);
    } catch (const std::exception& e) {
        m_error->setText(tr("Refused: %1").arg(QString::fromStdString(e.what())));
        return false;
    }
    m_error->clear();
    const Registration& g = m_outcome->registration;
    QString text = tr("R_WT:\n");
    for (int i = 0; i < 3; ++i)
        text += QString::asprintf("  %10.6f %10.6f %10.6f\n", g.R_WT(i, 0), g.R_WT(i, 1), g.R_WT(i, 2));
    text += tr("t_WT: %1 %2 %3 mm\n").arg(g.t_WT[0] * 1e3, 0, 'f', 3).arg(g.t_WT[1] * 1e3, 0, 'f', 3).arg(g.t_WT[2] * 1e3, 0, 'f', 3);
    text += tr("rms residual %1 mm over %2 pairs, %3 frames").arg(g.rmsResidual * 1e3, 0, 'f', 4).arg(g.pairsUsed).arg(m_outcome->frames);
    if (!m_outcome->missing.empty()) {
        QStringList missing;
        for (const std::string& n : m_outcome->missing) missing << QString::fromStdString(n);
        text += tr("\nnot seen in the window: %1").arg(missing.join(", "));
    }
    m_result->setText(text);
    for (const auto& [name, residual] : m_outcome->description.residualsM) {
        const int row = m_residuals->rowCount();
        m_residuals->insertRow(row);
        m_residuals->setItem(row, 0, new QTableWidgetItem(QString::fromStdString(name)));
        m_residuals->setItem(row, 1, new QTableWidgetItem(QString::number(residual * 1e3, 'f', 4)));
    }
    m_save->setEnabled(true);
    return true;
}

QString RegistrationDialog::resultText() const { return m_result->text(); }
QString RegistrationDialog::errorText() const { return m_error->text(); }

bool RegistrationDialog::save() {
    if (!m_outcome) {
        m_error->setText(tr("Nothing to save: compute a registration first."));
        return false;
    }
    try {
        session::saveRegistration(m_dir, m_outcome->description);
    } catch (const std::exception& e) {
        m_error->setText(QString::fromStdString(e.what()));
        return false;
    }
    emit saved();
    return true;
}

// ---- ReestimateDialog ----------------------------------------------------------------------

ReestimateDialog::ReestimateDialog(const session::ReestimateSettings& base, double t0, double t1, QWidget* parent)
    : QDialog(parent), m_base(base) {
    setWindowTitle(tr("Re-estimate the session"));
    auto* layout = new QVBoxLayout(this);
    auto* form = new QFormLayout;
    const SamplePipelineOptions& po = base.pipeline;
    m_model = new QComboBox(this);
    m_model->addItem("Algorithm 1", int(EstimatorModel::Algorithm1));
    m_model->addItem("Cosserat (inverse)", int(EstimatorModel::Cosserat));
    m_model->setCurrentIndex(po.model == EstimatorModel::Cosserat ? 1 : 0);
    form->addRow(tr("Model"), m_model);
    m_scheme = new QComboBox(this);
    for (Scheme sc : {Scheme::Paper, Scheme::Midpoint, Scheme::Midpoint2}) m_scheme->addItem(toString(sc), int(sc));
    m_scheme->setCurrentIndex(m_scheme->findData(int(po.estimator.scheme)));
    form->addRow(tr("Scheme"), m_scheme);
    m_links = new QSpinBox(this);
    m_links->setRange(1, kMaxLinksPerSegment);
    m_links->setValue(po.estimator.linksPerSegment);
    form->addRow(tr("Links per segment"), m_links);
    m_filterOn = new QCheckBox(tr("Butterworth low-pass"), this);
    m_filterOn->setChecked(po.filter.on);
    form->addRow(tr("Filter"), m_filterOn);
    m_order = new QSpinBox(this);
    m_order->setRange(1, 8);
    m_order->setValue(po.filter.order);
    form->addRow(tr("Order"), m_order);
    m_cutoff = new QDoubleSpinBox(this);
    m_cutoff->setRange(0.1, 1e5);
    m_cutoff->setSuffix(" Hz");
    m_cutoff->setValue(po.filter.cutoffHz);
    form->addRow(tr("Cutoff"), m_cutoff);
    m_zeroPhase = new QCheckBox(tr("zero phase (forward-backward, offline)"), this);
    m_zeroPhase->setChecked(base.filterMode == session::FilterMode::ZeroPhase);
    form->addRow(QString(), m_zeroPhase);
    m_tares = new QCheckBox(tr("apply the recorded tares (events.csv)"), this);
    m_tares->setChecked(base.recordedTares);
    form->addRow(tr("Tares"), m_tares);
    auto timeBox = [this](double v) {
        auto* b = new QDoubleSpinBox(this);
        b->setRange(-1e7, 1e7);
        b->setDecimals(3);
        b->setSuffix(" s");
        b->setValue(v);
        return b;
    };
    m_from = timeBox(std::isfinite(base.fromT) ? std::max(base.fromT, t0) : t0);
    m_to = timeBox(std::isfinite(base.toT) ? std::min(base.toT, t1) : t1);
    auto* range = new QHBoxLayout;
    range->addWidget(m_from);
    range->addWidget(new QLabel(tr("to"), this));
    range->addWidget(m_to);
    form->addRow(tr("Range"), range);
    m_label = new QLineEdit(this);
    form->addRow(tr("Label"), m_label);
    layout->addLayout(form);
    auto* box = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
    box->button(QDialogButtonBox::Ok)->setText(tr("Run"));
    layout->addWidget(box);
    connect(box, &QDialogButtonBox::accepted, this, &QDialog::accept);
    connect(box, &QDialogButtonBox::rejected, this, &QDialog::reject);
    auto relabel = [this] {
        if (!m_labelEdited) m_label->setText(defaultLabel());
        const bool on = m_filterOn->isChecked();
        m_order->setEnabled(on);
        m_cutoff->setEnabled(on);
        m_zeroPhase->setEnabled(on);
        m_scheme->setEnabled(m_model->currentData().toInt() == int(EstimatorModel::Algorithm1));
    };
    connect(m_model, &QComboBox::currentIndexChanged, this, relabel);
    connect(m_scheme, &QComboBox::currentIndexChanged, this, relabel);
    connect(m_links, &QSpinBox::valueChanged, this, relabel);
    connect(m_filterOn, &QCheckBox::toggled, this, relabel);
    connect(m_order, &QSpinBox::valueChanged, this, relabel);
    connect(m_cutoff, &QDoubleSpinBox::valueChanged, this, relabel);
    connect(m_zeroPhase, &QCheckBox::toggled, this, relabel);
    connect(m_tares, &QCheckBox::toggled, this, relabel);
    connect(m_label, &QLineEdit::textEdited, this, [this] { m_labelEdited = true; });
    relabel();
}

session::ReestimateSettings ReestimateDialog::settings() const {
    session::ReestimateSettings s = m_base;
    s.pipeline.model = static_cast<EstimatorModel>(m_model->currentData().toInt());
    s.pipeline.estimator.scheme = static_cast<Scheme>(m_scheme->currentData().toInt());
    s.pipeline.estimator.linksPerSegment = m_links->value();
    s.pipeline.filter.on = m_filterOn->isChecked();
    s.pipeline.filter.order = m_order->value();
    s.pipeline.filter.cutoffHz = m_cutoff->value();
    s.filterMode = m_filterOn->isChecked() && m_zeroPhase->isChecked() ? session::FilterMode::ZeroPhase
                                                                        : session::FilterMode::Causal;
    s.recordedTares = m_tares->isChecked();
    s.fromT = m_from->value();
    s.toT = m_to->value();
    return s;
}

QString ReestimateDialog::defaultLabel() const {
    const session::ReestimateSettings s = settings();
    QString l = s.pipeline.model == EstimatorModel::Cosserat
                    ? QString("cosserat")
                    : QString("algorithm1-%1-%2").arg(toString(s.pipeline.estimator.scheme)).arg(s.pipeline.estimator.linksPerSegment);
    if (!s.pipeline.filter.on)
        l += "-unfiltered";
    else
        l += QString("-%1-%2hz%3").arg(s.pipeline.filter.order).arg(s.pipeline.filter.cutoffHz).arg(
            s.filterMode == session::FilterMode::ZeroPhase ? "-zero-phase" : "");
    if (!s.recordedTares) l += "-no-tares";
    return l;
}

QString ReestimateDialog::label() const {
    // A file name: letters, digits, '.', '-', '_' only.
    QString l = m_label->text().trimmed();
    l.replace(QRegularExpression("[^A-Za-z0-9._-]"), "_");
    return l.isEmpty() ? defaultLabel() : l;
}

}  // namespace ctr::gui
