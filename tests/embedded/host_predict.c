/* Host driver of an exported model header (alcal export --format c): reads a
 * configuration CSV (header line, then q0..q{n-1} in degrees) on stdin and prints each
 * pose as x,y,z,qw,qx,qy,qz (%.9g: every float digit). */
#include <stdio.h>
#include <stdlib.h>

#include "model.h"

int main(void) {
  char line[4096];
  if (!fgets(line, sizeof line, stdin)) return 1; /* the header */
  while (fgets(line, sizeof line, stdin)) {
    float q[ALCAL_MODEL_JOINTS], pose[7];
    char *p = line;
    int i;
    for (i = 0; i < ALCAL_MODEL_JOINTS; ++i) {
      char *end;
      q[i] = strtof(p, &end);
      if (end == p) return 2;
      p = end + 1; /* the comma */
    }
    alcal_model_predict(q, pose);
    for (i = 0; i < 7; ++i) printf("%s%.9g", i ? "," : "", (double)pose[i]);
    printf("\n");
  }
  return 0;
}
