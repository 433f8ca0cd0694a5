#pragma once
/// Symbol visibility of ctr_devices. It is a shared library so that the application and every
/// plugin share one copy of Device's meta-object, of DeviceFactory's type information (its
/// exceptions cross the plugin boundary) and of the registry code.

#include <QtCore/qglobal.h>

#if defined(CTR_DEVICES_BUILDING)
#define CTR_DEVICES_EXPORT Q_DECL_EXPORT
#else
#define CTR_DEVICES_EXPORT Q_DECL_IMPORT
#endif
