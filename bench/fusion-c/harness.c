/*
 * Runs x-io Fusion's AHRS over the inputs of bench/fusion-c/run.sh, through step6/step9,
 * the functions callgrind counts. Fusion itself is fetched by run.sh at run time.
 *
 *   harness <6|9> <inputs.csv>
 *
 * inputs.csv: gx,gy,gz [rad/s], ax,ay,az [m/s^2], mx,my,mz [uT], dt [s] per line, written by
 * reckon's orientation bench binary. Units are converted to Fusion's (deg/s, g) before the
 * counted calls.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "Fusion.h"

#define MAX_SAMPLES 100000

typedef struct {
    FusionVector gyro_dps;
    FusionVector accel_g;
    FusionVector mag_ut;
} Sample;

static Sample samples[MAX_SAMPLES];

__attribute__((noinline)) void step6(FusionAhrs *ahrs, const Sample *s) {
    FusionAhrsUpdateNoMagnetometer(ahrs, s->gyro_dps, s->accel_g);
}

__attribute__((noinline)) void step9(FusionAhrs *ahrs, const Sample *s) {
    FusionAhrsUpdate(ahrs, s->gyro_dps, s->accel_g, s->mag_ut);
}

int main(int argc, char **argv) {
    if (argc != 3 || (strcmp(argv[1], "6") != 0 && strcmp(argv[1], "9") != 0)) {
        fprintf(stderr, "usage: %s <6|9> <inputs.csv>\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[2], "r");
    if (f == NULL) {
        perror(argv[2]);
        return 1;
    }
    const float rad_to_deg = 57.29577951308232f;
    const float g = 9.80665f;
    int n = 0;
    float dt = 0.01f;
    float v[10];
    while (n < MAX_SAMPLES &&
           fscanf(f, "%f,%f,%f,%f,%f,%f,%f,%f,%f,%f", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                  &v[6], &v[7], &v[8], &v[9]) == 10) {
        Sample *s = &samples[n++];
        for (int i = 0; i < 3; i++) {
            s->gyro_dps.array[i] = v[i] * rad_to_deg;
            s->accel_g.array[i] = v[3 + i] / g;
            s->mag_ut.array[i] = v[6 + i];
        }
        dt = v[9];
    }
    fclose(f);
    if (n == 0) {
        fprintf(stderr, "%s: no samples\n", argv[2]);
        return 1;
    }

    /* The same settings as reckon's AhrsSettings::default(). */
    FusionAhrs ahrs;
    FusionAhrsInitialise(&ahrs);
    const FusionAhrsSettings settings = {
        .sampleRate = 1.0f / dt,
        .convention = FusionConventionEnu,
        .gain = 0.5f,
        .gyroscopeRange = 0.0f,
        .accelerationRejection = 10.0f,
        .magneticRejection = 10.0f,
        .rejectionTimeout = 5.0f,
    };
    FusionAhrsSetSettings(&ahrs, &settings);

    const int nine = strcmp(argv[1], "9") == 0;
    for (int i = 0; i < n; i++) {
        if (nine) {
            step9(&ahrs, &samples[i]);
        } else {
            step6(&ahrs, &samples[i]);
        }
    }
    const FusionEuler e = FusionQuaternionToEuler(FusionAhrsGetQuaternion(&ahrs));
    printf("fusion %s-axis: %d updates, final roll/pitch/yaw [%g, %g, %g] deg\n", argv[1], n,
           e.angle.roll, e.angle.pitch, e.angle.yaw);
    return 0;
}
