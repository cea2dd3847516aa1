// Fuzzes the spec document reader (env/net/spec_document.h), what a client runs on the document
// of any spec reply heard on the bus: any input gives an env spec or one SpecDocumentError,
// never a crash, another exception or an allocation the input's size does not bound; whatever
// parses writes back to a document that reads back to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "env/net/spec_document.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  armenv::net::EnvSpec spec;
  try {
    spec = armenv::net::DecodeSpecDocument(text);
  } catch (const armenv::net::SpecDocumentError&) {
    return 0;
  }
  // a valid document round-trips: written again, it reads back to the same document
  const std::string again = armenv::net::EncodeSpecDocument(spec);
  if (armenv::net::EncodeSpecDocument(armenv::net::DecodeSpecDocument(again)) != again) {
    std::abort();
  }
  (void)armenv::net::DescribeSpecDifferences(text, again);
  return 0;
}
