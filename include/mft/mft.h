/* mft/mft.h: the whole public API of libmft.
 *
 * libmft simulates the adhesive contact of a rigid sphere with a rough viscoelastic substrate:
 * loading by a discrete Fuller–Tabor model with JKR micro-contacts, unloading by Muller's
 * viscoelastic detachment law at every micro-contact (MFT). docs/model.md has the equations;
 * each header is the manual of its module. */
#ifndef MFT_MFT_H
#define MFT_MFT_H

#include "mft/status.h"
#include "mft/material.h"
#include "mft/jkr.h"
#include "mft/muller.h"
#include "mft/surface.h"
#include "mft/contact.h"
#include "mft/scenario.h"
#include "mft/run.h"
#include "mft/plot.h"
#include "mft/paper.h"
#include "mft/fit.h"

#endif
