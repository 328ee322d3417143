#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

namespace tvcast {

// GDCM allocates (and clears) whatever length a data element declares before it finds that the
// file is shorter: a 1 KiB file can make it take 4 GiB. This walks a DICOM file's data elements
// (preamble, then explicit or implicit VR little endian, nested sequences and items included)
// and returns why it must not be read — an element whose declared length runs past the file's
// end, naming the element — or "" when none does (or the layout is one it does not walk:
// big endian, deflated; GDCM reads those as before).
std::string dicomLengthProblem(std::span<const std::uint8_t> file);

// The same for a file on disk: InputError naming the file when a length runs past its end.
void checkDicomLengths(const std::filesystem::path& file);

}  // namespace tvcast
