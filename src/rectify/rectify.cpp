#include "diastereo/rectify/rectify.hpp"
