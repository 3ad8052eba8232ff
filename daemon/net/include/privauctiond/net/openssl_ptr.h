// std::unique_ptr for OpenSSL objects: OpensslPtr<X509, X509_free> frees with the library's own
// function. Shared by the PKI code and its tests.
#pragma once

#include <memory>

namespace privauctiond::net {

template <auto kFree>
struct OpensslFree {
  template <typename T>
  void operator()(T* p) const {
    kFree(p);
  }
};

template <typename T, auto kFree>
using OpensslPtr = std::unique_ptr<T, OpensslFree<kFree>>;

}  // namespace privauctiond::net
