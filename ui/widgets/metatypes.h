#pragma once
/// Qt meta-type declarations for the core values that cross the widgets' signals
/// (QSignalSpy, QVariant, queued connections). Declared once, here: a second
/// Q_DECLARE_METATYPE of the same type elsewhere is a redefinition, so other modules include this
/// header instead of declaring their own.

#include <QMetaType>

#include "ctr/configuration.h"
#include "ctr/robot.h"

Q_DECLARE_METATYPE(ctr::Configuration)
Q_DECLARE_METATYPE(ctr::Robot)
