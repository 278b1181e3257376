#include <handeye/project/project.h>
