// Small helpers for reading cfddem's own HDF5 files with the HDF5 library itself (rank 0), where a damaged
// file must give one clear message rather than a library stack dump.
#pragma once
#include <hdf5.h>

namespace cfddem::io {

// HDF5 errors are ours to report: no library stack dump on stderr while a file is checked.
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &fn_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, fn_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t fn_ = nullptr;
  void* data_ = nullptr;
};

}  // namespace cfddem::io
