/* Firmware of the exported-model test: the poses of the configurations compiled into it
 * (configurations.h), printed through semihosting as x,y,z,qw,qx,qy,qz (%.9g). */
#include <stdio.h>

#include "model.h"
/* after the model: it sizes its rows by ALCAL_MODEL_JOINTS */
#include "configurations.h"

int main(void) {
  int n, i;
  for (n = 0; n < CONFIGURATION_COUNT; ++n) {
    float pose[7];
    alcal_model_predict(configurations[n], pose);
    for (i = 0; i < 7; ++i) printf("%s%.9g", i ? "," : "", (double)pose[i]);
    printf("\n");
  }
  return 0;
}
