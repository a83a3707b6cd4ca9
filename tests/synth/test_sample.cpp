#include "sample/samples.h"
#include "test_util.h"

TEST(Sample, Names) { EXPECT_FALSE(synth::sample_names().empty()); }
