// Precompiled header for the libtorch translation units of core/.
// Never include this from a public header.
#pragma once
#include <torch/torch.h>
