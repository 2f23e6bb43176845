<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SlidingModeController" guid="{61536c25-9d3c-88e5-9d49-89ea2ddc6872}" description="Adaptive super-twisting sliding-mode control (ASTSMC, ASTSMCSC) of a 2-link arm, with the paper's comparison controllers" generationTool="astsmc-fmu 0.1.0" version="0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="SlidingModeController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="1/s2"><BaseUnit s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Controller" description="Control law">
      <Enumeration>
        <Item name="ASTSMC" value="1" description="adaptive super-twisting sliding-mode control, eq. (7)"/>
        <Item name="ASTSMCSC" value="2" description="ASTSMC with saturation compensation, eqs. (25)-(30)"/>
        <Item name="ANFTSMC" value="3" description="adaptive non-singular fast terminal SMC, eq. (38) (ref. [26])"/>
        <Item name="ANSMC" value="4" description="adaptive nonlinear SMC, eq. (39) (ref. [36])"/>
        <Item name="CTC_PD" value="5" description="computed-torque PD baseline tau = C0 dq + G0 + M0 (ddq_ref - Kd de - Kp e)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="AdaptiveLaw" description="Adaptive law of L for ASTSMC and ASTSMCSC">
      <Enumeration>
        <Item name="paper_eq8" value="1" description="eq. (8)/(30): dL = r sign(|s| - sigma) while L &gt;= L_min, kappa below"/>
        <Item name="ref29_eq40" value="2" description="eq. (40), ref. [29]: dL = r while |s| &gt; 0, else 0"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="ChiForm" description="Auxiliary system (26) of ASTSMCSC">
      <Enumeration>
        <Item name="printed" value="1" description="as printed: dchi = -a chi + (tau - tau_cmd)"/>
        <Item name="m0_scaled" value="2" description="dchi = -a chi + M0^-1 (tau - tau_cmd), exact cancellation in ds_bar"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model messages: initialization diagnostics such as the gain condition"/>
    <Category name="logStatusWarning" description="Warnings: findings logged with status fmi2Warning by a call that did its job and returns fmi2OK (always passed to the logger)"/>
    <Category name="logStatusError" description="Messages of calls that return fmi2Error (always passed to the logger)"/>
    <Category name="logStatusFatal" description="Messages of calls that return fmi2Fatal (always passed to the logger)"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="q[1]" valueReference="0" description="Measured angle of joint 1" causality="input" variability="continuous">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="q[2]" valueReference="1" description="Measured angle of joint 2" causality="input" variability="continuous">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="dq[1]" valueReference="2" description="Measured velocity of joint 1" causality="input" variability="continuous">
      <Real start="0.0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="dq[2]" valueReference="3" description="Measured velocity of joint 2" causality="input" variability="continuous">
      <Real start="0.0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="q_ref[1]" valueReference="4" description="Reference angle of joint 1" causality="input" variability="continuous">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="q_ref[2]" valueReference="5" description="Reference angle of joint 2" causality="input" variability="continuous">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="dq_ref[1]" valueReference="6" description="Reference velocity of joint 1" causality="input" variability="continuous">
      <Real start="0.0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="dq_ref[2]" valueReference="7" description="Reference velocity of joint 2" causality="input" variability="continuous">
      <Real start="0.0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="ddq_ref[1]" valueReference="8" description="Reference acceleration of joint 1" causality="input" variability="continuous">
      <Real start="0.0" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="ddq_ref[2]" valueReference="9" description="Reference acceleration of joint 2" causality="input" variability="continuous">
      <Real start="0.0" unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="tau[1]" valueReference="10" description="Saturated torque of joint 1 (what the plant gets), eq. (25)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="tau[2]" valueReference="11" description="Saturated torque of joint 2 (what the plant gets), eq. (25)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="tau_cmd[1]" valueReference="12" description="Commanded torque of joint 1 before saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="tau_cmd[2]" valueReference="13" description="Commanded torque of joint 2 before saturation" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="e[1]" valueReference="14" description="Tracking error q - q_ref of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="e[2]" valueReference="15" description="Tracking error q - q_ref of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="s[1]" valueReference="16" description="Sliding variable of joint 1 (s_bar = s - chi for ASTSMCSC; the law's own surface for ANFTSMC/ANSMC)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="s[2]" valueReference="17" description="Sliding variable of joint 2 (s_bar = s - chi for ASTSMCSC; the law's own surface for ANFTSMC/ANSMC)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="L" valueReference="18" description="Adaptive coefficient L at this communication point (ASTSMC/ASTSMCSC; L0 otherwise)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="delta[1]" valueReference="19" description="delta of eq. (7) (ASTSMC/ASTSMCSC) or delta_hat of eq. (39) (ANSMC), joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="delta[2]" valueReference="20" description="delta of eq. (7) (ASTSMC/ASTSMCSC) or delta_hat of eq. (39) (ANSMC), joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="chi[1]" valueReference="21" description="Auxiliary state chi of eq. (26), joint 1 (ASTSMCSC; 0 otherwise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="chi[2]" valueReference="22" description="Auxiliary state chi of eq. (26), joint 2 (ASTSMCSC; 0 otherwise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="b_hat[1]" valueReference="23" description="Adaptive gain b0_hat of eq. (38) (ANFTSMC; 0 otherwise)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="b_hat[2]" valueReference="24" description="Adaptive gain b1_hat of eq. (38) (ANFTSMC; 0 otherwise)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="b_hat[3]" valueReference="25" description="Adaptive gain b2_hat of eq. (38) (ANFTSMC; 0 otherwise)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="gain_condition_ok" valueReference="26" description="Whether the gain condition (11) 9 k1^2 k2^2 + 8 k2^2 k3 &lt; 4 k3 k4 holds on both joints" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="controller" valueReference="27" description="Control law" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Controller" start="1"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="adaptive_law" valueReference="28" description="Adaptive law of L (ASTSMC, ASTSMCSC)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="AdaptiveLaw" start="1"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="chi_form" valueReference="29" description="Form of the auxiliary system (26) (ASTSMCSC)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="ChiForm" start="1"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="alpha" valueReference="30" description="Exponent alpha of the surface (2), 0 &lt; alpha &lt; 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="theta[1]" valueReference="31" description="Switching threshold theta of mu (3) on |e|^(1-alpha), joint 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="theta[2]" valueReference="32" description="Switching threshold theta of mu (3) on |e|^(1-alpha), joint 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="hbar1[1]" valueReference="33" description="Linear gain hbar1 of the surface (2), joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="hbar1[2]" valueReference="34" description="Linear gain hbar1 of the surface (2), joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="hbar2[1]" valueReference="35" description="Gain hbar2 of the terminal term of the surface (2), joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="hbar2[2]" valueReference="36" description="Gain hbar2 of the terminal term of the surface (2), joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="k1[1]" valueReference="37" description="Gain k1 of eq. (7), joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="k1[2]" valueReference="38" description="Gain k1 of eq. (7), joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="k2[1]" valueReference="39" description="Gain k2 of eq. (7), joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="k2[2]" valueReference="40" description="Gain k2 of eq. (7), joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="k3[1]" valueReference="41" description="Gain k3 of eq. (7), joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="k3[2]" valueReference="42" description="Gain k3 of eq. (7), joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="k4[1]" valueReference="43" description="Gain k4 of eq. (7), joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="k4[2]" valueReference="44" description="Gain k4 of eq. (7), joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="L0" valueReference="45" description="Initial adaptive coefficient L (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="L_min" valueReference="46" description="Floor L_min of law (8) (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="r" valueReference="47" description="Rate r of laws (8) and (40) (&gt; 0); with (8), sample_period must be shorter than L_min/r" causality="parameter" variability="fixed" initial="exact">
      <Real start="10.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="kappa" valueReference="48" description="Recovery rate kappa of law (8) below L_min (&gt; 0)" causality="parameter" variability="tunable" initial="exact">
      <Real start="2.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="sigma" valueReference="49" description="Dead zone sigma of law (8) on ||s|| (&gt;= 0; not given by the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.05" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="a[1]" valueReference="50" description="Decay rate a of the auxiliary system (26), joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="5.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="a[2]" valueReference="51" description="Decay rate a of the auxiliary system (26), joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="5.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="tau_max[1]" valueReference="52" description="Upper torque limit tau_u of joint 1, eq. (25)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000.0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="tau_max[2]" valueReference="53" description="Upper torque limit tau_u of joint 2, eq. (25)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000.0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="tau_min[1]" valueReference="54" description="Lower torque limit tau_l of joint 1, eq. (25) (&lt;= tau_max[1])" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1000000.0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="tau_min[2]" valueReference="55" description="Lower torque limit tau_l of joint 2, eq. (25) (&lt;= tau_max[2])" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1000000.0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="m1_nom" valueReference="56" description="Nominal point mass of link 1 (m10, &gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.3" unit="kg"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="m2_nom" valueReference="57" description="Nominal point mass of link 2 (m20, &gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="kg"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="l1_nom" valueReference="58" description="Nominal length of link 1 (l10, &gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="m"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="l2_nom" valueReference="59" description="Nominal length of link 2 (l20, &gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" unit="m"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="J1_nom" valueReference="60" description="Nominal inertia at joint 1 (J10, &gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="3.0" unit="kg.m2"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="J2_nom" valueReference="61" description="Nominal inertia at joint 2 (J20, &gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="3.0" unit="kg.m2"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="g_nom" valueReference="62" description="Nominal gravitational acceleration" causality="parameter" variability="fixed" initial="exact">
      <Real start="9.8" unit="m/s2"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="anftsmc_l1[1]" valueReference="63" description="ANFTSMC surface gain l1, joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="anftsmc_l1[2]" valueReference="64" description="ANFTSMC surface gain l1, joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="anftsmc_l2[1]" valueReference="65" description="ANFTSMC surface gain l2, joint 1 (&gt; 0)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="anftsmc_l2[2]" valueReference="66" description="ANFTSMC surface gain l2, joint 2 (&gt; 0)" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="anftsmc_beta1" valueReference="67" description="ANFTSMC exponent beta1 (&gt;= 1)" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.0"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="anftsmc_beta2" valueReference="68" description="ANFTSMC exponent beta2 (1 &lt; beta2 &lt; 2)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="anftsmc_h[1]" valueReference="69" description="ANFTSMC linear reaching gain h, joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="5.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="anftsmc_h[2]" valueReference="70" description="ANFTSMC linear reaching gain h, joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="5.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="anftsmc_lambda0" valueReference="71" description="ANFTSMC adaptation rate of b0_hat" causality="parameter" variability="tunable" initial="exact">
      <Real start="50.0"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="anftsmc_lambda1" valueReference="72" description="ANFTSMC adaptation rate of b1_hat" causality="parameter" variability="tunable" initial="exact">
      <Real start="50.0"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="anftsmc_lambda2" valueReference="73" description="ANFTSMC adaptation rate of b2_hat" causality="parameter" variability="tunable" initial="exact">
      <Real start="20.0"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="ansmc_rho[1]" valueReference="74" description="ANSMC surface gain rho, joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="5.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="ansmc_rho[2]" valueReference="75" description="ANSMC surface gain rho, joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="5.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="ansmc_G[1]" valueReference="76" description="ANSMC surface matrix G (diagonal), joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="ansmc_G[2]" valueReference="77" description="ANSMC surface matrix G (diagonal), joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="ansmc_varsigma1[1]" valueReference="78" description="ANSMC reaching gain varsigma1, joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="20.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="ansmc_varsigma1[2]" valueReference="79" description="ANSMC reaching gain varsigma1, joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="20.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="ansmc_varsigma2[1]" valueReference="80" description="ANSMC adaptation rate varsigma2 of delta_hat, joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="10.0"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="ansmc_varsigma2[2]" valueReference="81" description="ANSMC adaptation rate varsigma2 of delta_hat, joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="10.0"/>
    </ScalarVariable>
    <!-- index 83 -->
    <ScalarVariable name="ctc_kp[1]" valueReference="82" description="CTC_PD proportional gain Kp, joint 1 (not in the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="100.0" unit="1/s2"/>
    </ScalarVariable>
    <!-- index 84 -->
    <ScalarVariable name="ctc_kp[2]" valueReference="83" description="CTC_PD proportional gain Kp, joint 2 (not in the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="100.0" unit="1/s2"/>
    </ScalarVariable>
    <!-- index 85 -->
    <ScalarVariable name="ctc_kd[1]" valueReference="84" description="CTC_PD derivative gain Kd, joint 1 (not in the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="20.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 86 -->
    <ScalarVariable name="ctc_kd[2]" valueReference="85" description="CTC_PD derivative gain Kd, joint 2 (not in the paper)" causality="parameter" variability="tunable" initial="exact">
      <Real start="20.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 87 -->
    <ScalarVariable name="sample_period" valueReference="86" description="Sample period Ts of the controller (&gt; 0; &lt; L_min/r for ASTSMC/ASTSMCSC with paper_eq8); a communication step takes every sample instant it spans" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.001" unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="11" dependencies="1 2 3 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="1 2 3 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="1 2 3 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="14" dependencies="1 2 3 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="" dependenciesKind=""/>
      <Unknown index="20" dependencies="" dependenciesKind=""/>
      <Unknown index="21" dependencies="" dependenciesKind=""/>
      <Unknown index="22" dependencies="" dependenciesKind=""/>
      <Unknown index="23" dependencies="" dependenciesKind=""/>
      <Unknown index="24" dependencies="" dependenciesKind=""/>
      <Unknown index="25" dependencies="" dependenciesKind=""/>
      <Unknown index="26" dependencies="" dependenciesKind=""/>
      <Unknown index="27" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="11" dependencies="1 2 3 4 5 6 7 8 9 10 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="1 2 3 4 5 6 7 8 9 10 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="1 2 3 4 5 6 7 8 9 10 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="14" dependencies="1 2 3 4 5 6 7 8 9 10 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="20" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="21" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="22" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="23" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="24" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="25" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="26" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="27" dependencies="28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
