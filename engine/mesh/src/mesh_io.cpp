#include "coab/mesh/mesh_io.h"
