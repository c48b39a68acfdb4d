// Anchor unit of the higs_torch_pch target, whose only product is the
// precompiled cmake/torch_pch.h that every torch unit reuses.
