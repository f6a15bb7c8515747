// The translation unit that builds the shared precompiled header core/torch_pch.h
// (target pd_torch_pch); every libtorch target of the build reuses that header.
