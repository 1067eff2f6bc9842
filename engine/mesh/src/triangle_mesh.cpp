#include "coab/mesh/triangle_mesh.h"
