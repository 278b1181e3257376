#include <handeye/imaging/imaging.h>
