// gfxcore/gfxcore.h: the whole public API.
#pragma once

#include <gfxcore/build_info.h>
#include <gfxcore/bvh.h>
#include <gfxcore/clip.h>
#include <gfxcore/cpu.h>
#include <gfxcore/material.h>
#include <gfxcore/math.h>
#include <gfxcore/raster.h>
#include <gfxcore/render.h>
#include <gfxcore/scene.h>
#include <gfxcore/scene_desc.h>
#include <gfxcore/shading.h>
#include <gfxcore/texture.h>
#include <gfxcore/threads.h>
#include <gfxcore/version.h>
#include <gfxcore/view.h>
