// Every file compiled once per ISA (see cmake/GfxcoreIsa.cmake) is built with
// GFXCORE_ISA=<isa>; code that such files define lives in namespace gfxcore::<isa>,
// including the inline lane types below, so no instruction of one ISA can end up in a
// function that another ISA's code calls.
#pragma once

#ifndef GFXCORE_ISA
#error "this header belongs to an ISA variant file (*_scalar.cpp, *_avx2.cpp, *_avx512.cpp)"
#endif
