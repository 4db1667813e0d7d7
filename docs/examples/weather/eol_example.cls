Data Type:                         AVAPS SOUNDING DATA, Channel 1/Descending
Project ID:                        DROPSIM-TEST
Release Site Type/Site ID:         Test aircraft/D20261224_120000_P.1
Release Location (lon,lat,alt):    008 00.00'E, 47 00.00'N, 8.000, 47.000, 3000.0
UTC Release Time (y,m,d,h,m,s):    2026, 12, 24, 12:00:00
Sonde Id/Sonde Type:               000000000/RD41
Reference Launch Data Source/Time: IWGADTS Format (IWG1)/12:00:00
System Operator/Comments:          none
Post Processing Comments:          Aspen Version 4.0
/
/
/
  Time  Press   Temp  Dewpt     RH   Ucmp   Vcmp    spd    dir   Wcmp    Lon    Lat    Ele    Azi    Alt     Qp     Qt    Qrh     Qu     Qv    QdZ
   sec     mb      C      C      %    m/s    m/s    m/s    deg    m/s    deg    deg    deg    deg      m   code   code   code   code   code   code
------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------ ------
   0.0  701.0   -8.0  999.0  999.0    9.0   -3.0  999.0  999.0  999.0 9999.0  999.0  999.0  999.0 3000.0  999.0  999.0  999.0  999.0  999.0  999.0
   1.0  705.0   -7.7  999.0  999.0    8.8   -2.9  999.0  999.0  999.0 9999.0  999.0  999.0  999.0 2950.0  999.0  999.0  999.0  999.0  999.0  999.0
  90.0  795.0   -2.0  999.0  999.0    6.5   -2.0  999.0  999.0  999.0 9999.0  999.0  999.0  999.0 2000.0  999.0  999.0  999.0  999.0  999.0  999.0
 180.0  899.0    4.0  999.0  999.0    4.0   -1.5  999.0  999.0  999.0 9999.0  999.0  999.0  999.0 1000.0  999.0  999.0  999.0  999.0  999.0  999.0
 230.0  956.0    6.5  999.0  999.0    2.5   -0.5  999.0  999.0  999.0 9999.0  999.0  999.0  999.0  500.0  999.0  999.0  999.0  999.0  999.0  999.0
