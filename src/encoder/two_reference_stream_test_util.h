// A stream coded as `ibrac encode --references 2` codes it (references_ahead.h:
// place_references_around, two_reference_order), for the tests that decode it back.
#pragma once

#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "encoder/encoder.h"
#include "encoder/references_ahead.h"

namespace ibrac::testing {

struct TwoReferenceStream {
  std::vector<uint8_t> file;         // the sequence header, then the records
  std::vector<uint64_t> offsets;     // where each record starts in `file`
  std::vector<EncodedFrame> frames;  // in stream order
  std::vector<CodingStep> steps;     // what each record is
};

// `enc` (two reference slots) over `cams`, references around windows of `max_angle`.
inline TwoReferenceStream code_two_reference_stream(Encoder& enc, const std::vector<Camera>& cams,
                                                    double max_angle) {
  const Vec3 c = enc.header().bounds.center();
  TwoReferenceStream s;
  s.file = enc.sequence_header();
  s.steps = two_reference_order(cams, c, place_references_around(cams, c, max_angle));
  for (const CodingStep& st : s.steps) {
    const uint32_t n = static_cast<uint32_t>(st.frame);
    StatusOr<EncodedFrame> f =
        st.kind == CodingStep::Kind::kPredicted
            ? enc.encode_predicted_from(cams[st.frame], n, st.slots)
            : enc.encode_placed_reference(cams[st.frame], n, st.slot,
                                          st.kind == CodingStep::Kind::kHiddenReference);
    EXPECT_TRUE(f.ok()) << f.status().message();
    if (!f.ok()) break;
    s.offsets.push_back(s.file.size());
    s.file.insert(s.file.end(), f->record.begin(), f->record.end());
    s.frames.push_back(std::move(*f));
  }
  return s;
}

}  // namespace ibrac::testing
