// Integrity check of a zip archive held in memory (the container of .higs
// maps, weights files and TorchScript modules). LibTorch's reader does not
// check the CRC-32 of the records it reads, so one flipped byte in tensor
// data would load as a wrong value (and a damaged code record can crash
// its parser); this walks the central directory, checks every record's
// bounds and CRC-32, and throws higs::Error naming the file and the record
// that fails.
#pragma once
#include <string>

namespace higs {

// `where` names the file in errors ("map file 'x.higs'"). Stored records
// are checked in place, deflated ones (LibTorch compresses its code records)
// are inflated to check size and CRC; other methods are refused.
void verify_zip_archive(const std::string& bytes, const std::string& where);

}  // namespace higs
