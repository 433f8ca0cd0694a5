#include "widgets/robot_editor.h"

#include <QFile>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QLocale>
#include <QPushButton>
#include <QRegularExpression>
#include <QTableWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <limits>

namespace ctr::ui {

namespace {

constexpr int kSiRole = Qt::UserRole;         ///< the exact SI value behind the cell
constexpr int kShownRole = Qt::UserRole + 1;  ///< the text the cell had when it was set

struct ColumnInfo {
    const char* header;
    int exponent;        ///< SI value = shown value * 10^exponent
    const char* field;   ///< robot.schema.md key
    const char* siUnit;  ///< unit of the numbers in validateRobot's messages
};

// Indexed by RobotEditor::Column.
const ColumnInfo kColumns[RobotEditor::ColumnCount] = {
    {"name", 0, "name", ""},
    {"OD (mm)", -3, "outer_diameter", "m"},
    {"ID (mm)", -3, "inner_diameter", "m"},
    {"straight (mm)", -3, "straight_length", "m"},
    {"curved (mm)", -3, "curved_length", "m"},
    {"curvature (1/m)", 0, "curvature", "1/m"},
    {"radius (mm)", -3, "", ""},
    {"E (GPa)", 9, "youngs_modulus", "Pa"},
    {"Poisson ν", 0, "poisson_ratio", ""},
    {"density (kg/m³)", 0, "density", "kg/m^3"},
    {"max strain (%)", -2, "max_strain", ""},
};

/// 12 significant digits: shows 2.8 for 0.0028 m * 1000 (2.8000000000000003) while keeping
/// every digit anyone types. The exact value is kept in kSiRole anyway.
QString formatNumber(double shown) {
    return QLocale::c().toString(shown, 'g', 12);
}

/// SI value shown in a column: si / 10^exponent.
double toShown(double si, int exponent) {
    const double scale = std::pow(10.0, std::abs(exponent));
    return exponent < 0 ? si * scale : si / scale;
}

/// Parses the operator's number and scales it to SI by shifting its decimal exponent in the
/// text, so "5.1" mm becomes exactly the double of 0.0051 (what the JSON file would hold). A
/// multiplication by 1e-3 would not: 5.1 * 1e-3 < 0.0051, and an ID typed equal to the OD would
/// pass as smaller.
bool parseScaled(const QString& typed, int exponent, double& si) {
    const QString text = typed.trimmed();
    bool ok = false;
    QString c = text;
    QLocale::c().toDouble(text, &ok);
    if (!ok) {
        // The operator's locale (a decimal comma). Group separators are refused: "1.140" must
        // not silently become 1140 in a German locale.
        QLocale locale;
        locale.setNumberOptions(QLocale::RejectGroupSeparator);
        locale.toDouble(text, &ok);
        if (!ok) return false;
        c.replace(locale.decimalPoint(), QStringLiteral("."));
        c.replace(locale.negativeSign(), QStringLiteral("-"));
        c.replace(locale.exponential(), QStringLiteral("e"), Qt::CaseInsensitive);
    }
    static const QRegularExpression number(
        QStringLiteral("^([+-]?(?:\\d+\\.?\\d*|\\.\\d+))(?:[eE]([+-]?\\d+))?$"));
    const QRegularExpressionMatch m = number.match(c);
    if (!m.hasMatch()) return false;
    const int e = (m.captured(2).isEmpty() ? 0 : m.captured(2).toInt()) + exponent;
    si = (m.captured(1) + QStringLiteral("e") + QString::number(e)).toLatin1().toDouble(&ok);
    return ok;
}

int columnOfField(const QString& key) {
    for (int c = 0; c < RobotEditor::ColumnCount; ++c) {
        if (c != RobotEditor::Radius && key == QLatin1String(kColumns[c].field)) return c;
    }
    return -1;
}

}  // namespace

RobotEditor::RobotEditor(QWidget* parent) : QWidget(parent) {
    m_name = new QLineEdit(this);
    m_name->setObjectName("robotName");
    m_name->setPlaceholderText(tr("robot name"));

    m_table = new QTableWidget(0, ColumnCount, this);
    m_table->setObjectName("tubeTable");
    QStringList headers;
    for (const ColumnInfo& c : kColumns) headers << QString::fromUtf8(c.header);
    m_table->setHorizontalHeaderLabels(headers);
    m_table->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    m_table->horizontalHeader()->setStretchLastSection(false);
    m_table->setSelectionBehavior(QAbstractItemView::SelectRows);
    m_table->setSelectionMode(QAbstractItemView::SingleSelection);
    m_table->horizontalHeaderItem(Radius)->setToolTip(tr("1 / curvature, read-only"));
    m_table->horizontalHeaderItem(OuterDiameter)->setToolTip(tr("Outer diameter"));
    m_table->horizontalHeaderItem(InnerDiameter)->setToolTip(tr("Inner diameter, 0 for a rod"));
    m_table->horizontalHeaderItem(Youngs)->setToolTip(tr("Young's modulus"));
    m_table->horizontalHeaderItem(MaxStrain)->setToolTip(
        tr("Bending strain past which an estimate is invalid "
           "(nylon about 3 %, superelastic NiTi 6-8 %)"));
    connect(m_table, &QTableWidget::itemChanged, this, [this](QTableWidgetItem* item) {
        if (m_filling) return;
        if (item->column() == Curvature) updateRadius(item->row());
        if (item->row() == m_markedRow && item->column() == m_markedColumn) clearError();
    });

    m_error = new QLabel(this);
    m_error->setObjectName("errorLabel");
    m_error->setWordWrap(true);
    m_error->setStyleSheet(QStringLiteral("color: #b00000"));
    m_error->setTextInteractionFlags(Qt::TextSelectableByMouse);
    m_error->hide();

    m_add = new QPushButton(tr("Add tube"), this);
    m_add->setObjectName("addTubeButton");
    connect(m_add, &QPushButton::clicked, this, &RobotEditor::addTube);
    m_remove = new QPushButton(tr("Remove tube"), this);
    m_remove->setObjectName("removeTubeButton");
    connect(m_remove, &QPushButton::clicked, this, [this] { removeTube(); });
    auto* open = new QPushButton(tr("Open..."), this);
    connect(open, &QPushButton::clicked, this, &RobotEditor::openDialog);
    auto* save = new QPushButton(tr("Save..."), this);
    connect(save, &QPushButton::clicked, this, &RobotEditor::saveDialog);
    auto* applyButton = new QPushButton(tr("Apply"), this);
    applyButton->setObjectName("applyButton");
    applyButton->setDefault(true);
    connect(applyButton, &QPushButton::clicked, this, [this] { apply(); });

    auto* nameRow = new QHBoxLayout;
    nameRow->addWidget(new QLabel(tr("Name:"), this));
    nameRow->addWidget(m_name, 1);

    auto* buttons = new QHBoxLayout;
    buttons->addWidget(m_add);
    buttons->addWidget(m_remove);
    buttons->addStretch(1);
    buttons->addWidget(open);
    buttons->addWidget(save);
    buttons->addWidget(applyButton);

    auto* note =
        new QLabel(tr("Tube 1 is the innermost; each tube must fit inside the next."), this);
    note->setStyleSheet(QStringLiteral("color: gray"));

    auto* layout = new QVBoxLayout(this);
    layout->addLayout(nameRow);
    layout->addWidget(m_table, 1);
    layout->addWidget(note);
    layout->addWidget(m_error);
    layout->addLayout(buttons);
    updateButtons();
}

void RobotEditor::setRobot(const Robot& robot) {
    m_base = robot;
    m_filling = true;
    m_name->setText(QString::fromStdString(robot.name));
    m_table->setRowCount(0);
    m_table->setRowCount(robot.tubeCount());
    for (int i = 0; i < robot.tubeCount(); ++i)
        setTube(i, robot.tubes[static_cast<std::size_t>(i)]);
    m_filling = false;
    clearError();
    updateButtons();
}

void RobotEditor::setTube(int row, const Tube& tube) {
    const bool wasFilling = m_filling;
    m_filling = true;
    m_table->setItem(row, Name, new QTableWidgetItem(QString::fromStdString(tube.name)));
    setNumber(row, OuterDiameter, tube.outerDiameter);
    setNumber(row, InnerDiameter, tube.innerDiameter);
    setNumber(row, Straight, tube.straightLength);
    setNumber(row, Curved, tube.curvedLength);
    setNumber(row, Curvature, tube.curvature);
    setNumber(row, Youngs, tube.youngsModulus);
    setNumber(row, Poisson, tube.poissonRatio);
    setNumber(row, Density, tube.density);
    setNumber(row, MaxStrain, tube.maxStrain);
    auto* radius = new QTableWidgetItem;
    radius->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
    radius->setForeground(palette().color(QPalette::Disabled, QPalette::Text));
    m_table->setItem(row, Radius, radius);
    updateRadius(row);
    m_filling = wasFilling;
}

void RobotEditor::setNumber(int row, int column, double si) {
    const QString text = formatNumber(toShown(si, kColumns[column].exponent));
    auto* item = new QTableWidgetItem(text);
    item->setData(kSiRole, si);
    item->setData(kShownRole, text);
    item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    m_table->setItem(row, column, item);
}

double RobotEditor::number(int row, int column, bool* ok) const {
    const QTableWidgetItem* item = m_table->item(row, column);
    bool parsed = false;
    double value = std::numeric_limits<double>::quiet_NaN();
    if (item) {
        const QString text = item->text().trimmed();
        if (item->data(kShownRole).toString() == text && item->data(kSiRole).isValid()) {
            // Untouched: the exact value, not the 12-digit text, so a round trip is exact.
            value = item->data(kSiRole).toDouble();
            parsed = true;
        } else {
            parsed = parseScaled(text, kColumns[column].exponent, value);
            if (!parsed) value = std::numeric_limits<double>::quiet_NaN();
        }
    }
    if (ok) *ok = parsed;
    return value;
}

Robot RobotEditor::robot() const {
    Robot r = m_base;
    r.name = m_name->text().toStdString();
    r.tubes.clear();
    for (int row = 0; row < m_table->rowCount(); ++row) {
        Tube t;
        const QTableWidgetItem* name = m_table->item(row, Name);
        t.name = name ? name->text().trimmed().toStdString() : std::string();
        t.outerDiameter = number(row, OuterDiameter);
        t.innerDiameter = number(row, InnerDiameter);
        t.straightLength = number(row, Straight);
        t.curvedLength = number(row, Curved);
        t.curvature = number(row, Curvature);
        t.youngsModulus = number(row, Youngs);
        t.poissonRatio = number(row, Poisson);
        t.density = number(row, Density);
        t.maxStrain = number(row, MaxStrain);
        r.tubes.push_back(t);
    }
    return r;
}

void RobotEditor::updateRadius(int row) {
    QTableWidgetItem* item = m_table->item(row, Radius);
    if (!item) return;
    bool ok = false;
    const double kappa = number(row, Curvature, &ok);
    QString text = QStringLiteral("-");
    if (ok && kappa > 0) text = QLocale::c().toString(1e3 / kappa, 'f', 1);
    if (ok && kappa == 0) text = QStringLiteral("∞ (straight)");
    const bool wasFilling = m_filling;
    m_filling = true;
    item->setText(text);
    item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    m_filling = wasFilling;
}

bool RobotEditor::validate(QString* error) {
    clearError();
    auto tubeLabel = [this](int row) {
        const QTableWidgetItem* name = m_table->item(row, Name);
        const QString n = name ? name->text().trimmed() : QString();
        return n.isEmpty() ? tr("tube %1").arg(row + 1) : tr("tube %1 \"%2\"").arg(row + 1).arg(n);
    };
    auto fail = [&](const QString& message, int row, int column) {
        showError(message, row, column);
        if (error) *error = message;
        return false;
    };
    // Unparsable text first: validateRobot would only see the NaN and say "must be finite".
    for (int row = 0; row < m_table->rowCount(); ++row) {
        for (int c = OuterDiameter; c < ColumnCount; ++c) {
            if (c == Radius) continue;
            bool ok = false;
            number(row, c, &ok);
            if (!ok) {
                const QTableWidgetItem* item = m_table->item(row, c);
                return fail(tr("%1, %2 [%3]: \"%4\" is not a number")
                                .arg(tubeLabel(row), QString::fromUtf8(kColumns[c].header),
                                     QString::fromLatin1(kColumns[c].field),
                                     item ? item->text() : QString()),
                            row, c);
            }
        }
    }
    try {
        validateRobot(robot(), "robot editor");
    } catch (const RobotError& e) {
        const QString field = QString::fromStdString(e.field());
        const QString reason = QString::fromStdString(e.reason());
        static const QRegularExpression tubeField(QStringLiteral("^tubes\\[(\\d+)\\]\\.(\\w+)$"));
        const QRegularExpressionMatch m = tubeField.match(field);
        if (m.hasMatch()) {
            const int row = m.captured(1).toInt();
            const int column = columnOfField(m.captured(2));
            QString message =
                column < 0 ? tr("%1 [%2]: %3").arg(tubeLabel(row), field, reason)
                           : tr("%1, %2 [%3]: %4")
                                 .arg(tubeLabel(row), QString::fromUtf8(kColumns[column].header),
                                      field, reason);
            // The core reports in SI; the table shows mm and GPa, so say which unit it means.
            if (column >= 0 && kColumns[column].siUnit[0] != '\0')
                message += tr(" (values in %1)").arg(QString::fromLatin1(kColumns[column].siUnit));
            // The table shows max strain in %, the core a fraction.
            if (column == MaxStrain) message += tr(" (values as fractions: 0.01 = 1 %)");
            return fail(message, row, column);
        }
        return fail(tr("%1: %2").arg(field, reason), -1, -1);
    }
    if (error) error->clear();
    return true;
}

bool RobotEditor::apply(QString* error) {
    if (!validate(error)) return false;
    emit robotChanged(robot());
    return true;
}

bool RobotEditor::loadFile(const QString& path, QString* error) {
    try {
        setRobot(loadRobotFile(QFile::encodeName(path).toStdString()));
        return true;
    } catch (const std::exception& e) {
        const QString message = QString::fromLocal8Bit(e.what());
        showError(message, -1, -1);
        if (error) *error = message;
        return false;
    }
}

bool RobotEditor::saveFile(const QString& path, QString* error) {
    if (!validate(error)) return false;
    try {
        saveRobotFile(robot(), QFile::encodeName(path).toStdString());
        return true;
    } catch (const std::exception& e) {
        const QString message = QString::fromLocal8Bit(e.what());
        showError(message, -1, -1);
        if (error) *error = message;
        return false;
    }
}

void RobotEditor::addTube() {
    const int n = m_table->rowCount();
    if (n >= kMaxTubes) return;
    Tube t;
    const Robot current = robot();
    const bool havePrevious = n > 0 && std::isfinite(current.tubes.back().outerDiameter) &&
                              std::isfinite(current.tubes.back().innerDiameter) &&
                              std::isfinite(current.tubes.back().straightLength) &&
                              std::isfinite(current.tubes.back().curvedLength);
    if (havePrevious) {
        // Around the current outer tube with 0.2 mm clearance, a similar wall, shorter: a valid
        // start that the operator then edits.
        const Tube& prev = current.tubes.back();
        t = prev;
        const double wall = std::clamp((prev.outerDiameter - prev.innerDiameter) / 2, 0.2e-3, 1e-3);
        t.innerDiameter = prev.outerDiameter + 0.2e-3;
        t.outerDiameter = t.innerDiameter + 2 * wall;
        t.straightLength = prev.straightLength * 0.7;
        t.curvedLength = prev.curvedLength * 0.7;
        t.curvature = prev.curvature * 0.7;
    } else {
        // A NiTi tube like the inner one of shared/spec/robot-nitinol-three-tube.json.
        t.outerDiameter = 0.92e-3;
        t.innerDiameter = 0.80e-3;
        t.straightLength = 0.300;
        t.curvedLength = 0.050;
        t.curvature = 14.0;
        t.youngsModulus = 58e9;
        t.poissonRatio = 0.33;
        t.density = 6450;
        t.maxStrain = 0.06;
    }
    t.name = tr("tube %1").arg(n + 1).toStdString();
    m_table->setRowCount(n + 1);
    setTube(n, t);
    clearError();
    updateButtons();
}

void RobotEditor::removeTube(int row) {
    if (row < 0) row = m_table->currentRow();
    if (row < 0) row = m_table->rowCount() - 1;
    if (row < 0 || row >= m_table->rowCount()) return;
    m_table->removeRow(row);
    clearError();
    updateButtons();
}

QString RobotEditor::errorText() const {
    return m_error->isHidden() ? QString() : m_error->text();
}

void RobotEditor::showError(const QString& message, int row, int column) {
    clearError();
    m_error->setText(message);
    m_error->show();
    if (row >= 0 && column >= 0 && row < m_table->rowCount()) {
        if (QTableWidgetItem* item = m_table->item(row, column)) {
            const bool wasFilling = m_filling;
            m_filling = true;
            item->setBackground(QColor(255, 205, 205));
            m_filling = wasFilling;
            m_table->scrollToItem(item);
            m_markedRow = row;
            m_markedColumn = column;
        }
    }
}

void RobotEditor::clearError() {
    m_error->clear();
    m_error->hide();
    if (m_markedRow >= 0 && m_markedRow < m_table->rowCount()) {
        if (QTableWidgetItem* item = m_table->item(m_markedRow, m_markedColumn)) {
            const bool wasFilling = m_filling;
            m_filling = true;
            item->setBackground(QBrush());
            m_filling = wasFilling;
        }
    }
    m_markedRow = m_markedColumn = -1;
}

void RobotEditor::updateButtons() {
    m_add->setEnabled(m_table->rowCount() < kMaxTubes);
    m_remove->setEnabled(m_table->rowCount() > 0);
}

void RobotEditor::openDialog() {
    const QString path = QFileDialog::getOpenFileName(
        this, tr("Open robot"), QString(), tr("Robot description (*.json);;All files (*)"));
    if (!path.isEmpty()) loadFile(path);
}

void RobotEditor::saveDialog() {
    const QString path = QFileDialog::getSaveFileName(
        this, tr("Save robot"), QString(), tr("Robot description (*.json);;All files (*)"));
    if (!path.isEmpty()) saveFile(path);
}

}  // namespace ctr::ui
